percas_annotator(normal_estimator
  ALGORITHM normal_estimation normal_estimation.cc
  ADAPTER normal_estimator_annotator.cc
  LINKS percas_annotator_common TBB::tbb opencv_core opencv_imgproc
  TEST_LIBRARIES percas_synth)
