percas_annotator(cluster_extractor
  ALGORITHM cluster_extraction cluster_extraction.cc convex_segmentation.cc enclosed_floors.cc
  ADAPTER cluster_extractor.cc
  LINKS percas_annotator_common
  TEST_LIBRARIES plane_detection normal_estimation percas_synth
  TEST_PLUGINS plane_annotator normal_estimator)
if(PERCAS_BUILD_TESTS)
  percas_add_test(convex_segmentation_test test/convex_segmentation_test.cc
    LIBRARIES cluster_extraction plane_detection normal_estimation percas_synth)
  percas_add_test(enclosed_floors_test test/enclosed_floors_test.cc
    LIBRARIES cluster_extraction plane_detection normal_estimation)
endif()
