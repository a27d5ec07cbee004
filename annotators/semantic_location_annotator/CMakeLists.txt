percas_annotator(semantic_location_annotator
  ADAPTER semantic_location_annotator.cc
  LINKS percas
  TEST_LIBRARIES percas_synth percas_annotator_test_support
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
