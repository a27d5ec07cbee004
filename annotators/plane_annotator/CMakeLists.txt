percas_annotator(plane_annotator
  ALGORITHM plane_detection plane_detection.cc
  ADAPTER plane_annotator.cc
  LINKS percas_annotator_common
  TEST_LIBRARIES normal_estimation percas_synth
  TEST_PLUGINS normal_estimator)
