percas_annotator(flat_object_annotator
  ALGORITHM flat_detection flat_detection.cc
  ADAPTER flat_object_annotator.cc
  LINKS percas_annotator_common TBB::tbb
  TEST_LIBRARIES percas_synth
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
