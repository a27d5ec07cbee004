# Helpers shared by the tabletop annotators: PCL conversion and plane geometry.
# Not part of libpercas: the framework stays free of PCL's heavy headers.
add_library(percas_annotator_common STATIC pcl_bridge.cc plane_geometry.cc organized_components.cc cluster_roi.cc support_plane.cc)
target_include_directories(percas_annotator_common PUBLIC ${PROJECT_SOURCE_DIR}/annotators)
target_link_libraries(percas_annotator_common PUBLIC percas percas_pcl)
target_compile_options(percas_annotator_common PRIVATE ${PERCAS_WARNINGS})

if(PERCAS_BUILD_TESTS)
  percas_add_test(plane_geometry_test test/plane_geometry_test.cc LIBRARIES percas_annotator_common)
endif()

if(PERCAS_BUILD_TESTS)
  add_library(percas_annotator_test_support STATIC test/single_object_scene.cc)
  target_include_directories(percas_annotator_test_support PUBLIC ${PROJECT_SOURCE_DIR}/annotators)
  target_link_libraries(percas_annotator_test_support PUBLIC percas percas_synth percas_test_support GTest::gtest)
  target_compile_options(percas_annotator_test_support PRIVATE ${PERCAS_WARNINGS})
endif()
