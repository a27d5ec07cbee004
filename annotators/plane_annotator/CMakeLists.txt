add_library(plane_detection STATIC plane_detection.cc)
target_link_libraries(plane_detection PUBLIC percas_annotator_common)
target_compile_options(plane_detection PRIVATE ${PERCAS_WARNINGS})

percas_add_plugin(plane_annotator SOURCES plane_annotator.cc LIBRARIES plane_detection)
target_compile_options(plane_annotator PRIVATE ${PERCAS_WARNINGS})

if(PERCAS_BUILD_TESTS)
  percas_add_test(plane_annotator_test test/plane_annotator_test.cc
                  LIBRARIES plane_detection normal_estimation percas_synth)
  add_dependencies(plane_annotator_test plane_annotator normal_estimator)
endif()
