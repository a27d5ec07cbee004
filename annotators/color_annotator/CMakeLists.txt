add_library(color_naming STATIC color_naming.cc)
target_link_libraries(color_naming PUBLIC percas)
target_compile_options(color_naming PRIVATE ${PERCAS_WARNINGS})

percas_add_plugin(color_annotator SOURCES color_annotator.cc LIBRARIES color_naming)
target_compile_options(color_annotator PRIVATE ${PERCAS_WARNINGS})

if(PERCAS_BUILD_TESTS)
  percas_add_test(color_annotator_test test/color_annotator_test.cc LIBRARIES color_naming percas_synth)
  add_dependencies(color_annotator_test color_annotator normal_estimator plane_annotator cluster_extractor)
endif()
