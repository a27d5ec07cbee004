percas_annotator(global_feature_annotator
  ALGORITHM global_descriptors global_descriptors.cc
  ADAPTER global_feature_annotator.cc
  LINKS percas percas_pcl
  TEST_LIBRARIES percas_synth percas_annotator_test_support
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
