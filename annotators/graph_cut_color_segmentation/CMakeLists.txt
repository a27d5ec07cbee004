percas_annotator(graph_cut_color_segmentation
  ALGORITHM graph_cut_color color_model.cc multi_label_graph_cut.cc color_graph.cc color_split.cc
  ADAPTER graph_cut_color_segmentation.cc
  LINKS percas_annotator_common color_naming yaml-cpp opencv_core TBB::tbb
  TEST_LIBRARIES percas_synth
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
# GCC's -O2 only vectorises loops of a known trip count; the data term's
# loop over the colour labels is most of the graph's construction.
target_compile_options(graph_cut_color PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fvect-cost-model=dynamic>)
