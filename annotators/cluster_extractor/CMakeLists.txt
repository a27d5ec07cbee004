add_library(cluster_extraction STATIC cluster_extraction.cc)
target_link_libraries(cluster_extraction PUBLIC percas_annotator_common)
target_compile_options(cluster_extraction PRIVATE ${PERCAS_WARNINGS})

percas_add_plugin(cluster_extractor SOURCES cluster_extractor.cc LIBRARIES cluster_extraction)
target_compile_options(cluster_extractor PRIVATE ${PERCAS_WARNINGS})

if(PERCAS_BUILD_TESTS)
  percas_add_test(cluster_extractor_test test/cluster_extractor_test.cc
                  LIBRARIES cluster_extraction plane_detection normal_estimation percas_synth)
  add_dependencies(cluster_extractor_test cluster_extractor plane_annotator normal_estimator)
endif()
