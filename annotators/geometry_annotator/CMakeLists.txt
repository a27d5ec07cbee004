add_library(box_fitting STATIC box_fitting.cc)
target_link_libraries(box_fitting PUBLIC percas_annotator_common)
target_compile_options(box_fitting PRIVATE ${PERCAS_WARNINGS})

percas_add_plugin(geometry_annotator SOURCES geometry_annotator.cc LIBRARIES box_fitting)
target_compile_options(geometry_annotator PRIVATE ${PERCAS_WARNINGS})

if(PERCAS_BUILD_TESTS)
  percas_add_test(geometry_annotator_test test/geometry_annotator_test.cc LIBRARIES box_fitting percas_synth)
  add_dependencies(geometry_annotator_test geometry_annotator color_annotator normal_estimator
                   plane_annotator cluster_extractor)
endif()
