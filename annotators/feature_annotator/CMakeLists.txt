percas_annotator(feature_annotator
  ALGORITHM keypoint_extraction keypoint_extraction.cc
  ADAPTER feature_annotator.cc
  LINKS percas opencv_core opencv_imgproc opencv_features2d
  TEST_LIBRARIES percas_synth percas_annotator_test_support
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
