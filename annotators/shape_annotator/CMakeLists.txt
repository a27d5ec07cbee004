percas_annotator(shape_annotator
  ALGORITHM shape_decision shape_decision.cc
  ADAPTER shape_annotator.cc
  LINKS percas
  TEST_LIBRARIES percas_synth
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor primitive_shape_annotator sac_model_annotator)
