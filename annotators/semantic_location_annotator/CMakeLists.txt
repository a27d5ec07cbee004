percas_annotator(semantic_location_annotator
  ALGORITHM semantic_map semantic_map.cc
  ADAPTER semantic_location_annotator.cc
  LINKS percas yaml-cpp
  TEST_LIBRARIES percas_synth percas_annotator_test_support
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
