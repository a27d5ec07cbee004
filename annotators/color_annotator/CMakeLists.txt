percas_annotator(color_annotator
  ALGORITHM color_naming color_naming.cc
  ADAPTER color_annotator.cc
  LINKS percas
  TEST_LIBRARIES percas_synth
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
