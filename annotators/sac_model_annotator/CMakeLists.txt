percas_annotator(sac_model_annotator
  ALGORITHM primitive_fitting primitive_fitting.cc
  ADAPTER sac_model_annotator.cc
  LINKS percas_annotator_common
  TEST_LIBRARIES percas_synth
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor primitive_shape_annotator)
