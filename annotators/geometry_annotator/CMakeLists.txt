percas_annotator(geometry_annotator
  ALGORITHM box_fitting box_fitting.cc
  ADAPTER geometry_annotator.cc
  LINKS percas_annotator_common
  TEST_LIBRARIES percas_synth
  TEST_PLUGINS color_annotator normal_estimator plane_annotator cluster_extractor primitive_shape_annotator)
