percas_annotator(primitive_shape_annotator
  ALGORITHM footprint_fitting footprint_fitting.cc
  ADAPTER primitive_shape_annotator.cc
  LINKS percas_annotator_common
  TEST_LIBRARIES percas_synth
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
