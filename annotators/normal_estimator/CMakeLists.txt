add_library(normal_estimation STATIC normal_estimation.cc)
target_link_libraries(normal_estimation PUBLIC percas_annotator_common)
target_compile_options(normal_estimation PRIVATE ${PERCAS_WARNINGS})
set_target_properties(normal_estimation PROPERTIES UNITY_BUILD OFF)

percas_add_plugin(normal_estimator SOURCES normal_estimator_annotator.cc LIBRARIES normal_estimation)
target_compile_options(normal_estimator PRIVATE ${PERCAS_WARNINGS})

if(PERCAS_BUILD_TESTS)
  percas_add_test(normal_estimator_test test/normal_estimator_test.cc LIBRARIES normal_estimation)
  add_dependencies(normal_estimator_test normal_estimator)
endif()
