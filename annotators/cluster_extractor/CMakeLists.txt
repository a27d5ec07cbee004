percas_annotator(cluster_extractor
  ALGORITHM cluster_extraction cluster_extraction.cc convex_segmentation.cc enclosed_floors.cc low_parts.cc sensor_view.cc
  ADAPTER cluster_extractor.cc
  LINKS percas_annotator_common
  TEST_LIBRARIES plane_detection normal_estimation percas_synth
  TEST_PLUGINS plane_annotator normal_estimator)
if(PERCAS_BUILD_TESTS)
  # Real labelled frames segmented the way the annotator does, for the tests.
  add_library(cluster_extraction_test_fixture STATIC test/real_frame_segmentation.cc)
  target_link_libraries(cluster_extraction_test_fixture PUBLIC cluster_extraction plane_detection normal_estimation percas)
  target_compile_options(cluster_extraction_test_fixture PRIVATE ${PERCAS_WARNINGS})
  percas_add_test(convex_segmentation_test test/convex_segmentation_test.cc
    LIBRARIES cluster_extraction_test_fixture percas_synth)
  percas_add_test(enclosed_floors_test test/enclosed_floors_test.cc LIBRARIES cluster_extraction_test_fixture)
  percas_add_test(low_parts_test test/low_parts_test.cc LIBRARIES cluster_extraction_test_fixture)
endif()
