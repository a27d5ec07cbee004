percas_annotator(cluster_extractor
  ALGORITHM cluster_extraction cluster_extraction.cc
  ADAPTER cluster_extractor.cc
  LINKS percas_annotator_common
  TEST_LIBRARIES plane_detection normal_estimation percas_synth
  TEST_PLUGINS plane_annotator normal_estimator)
