percas_annotator(identity_resolution
  ALGORITHM identity_resolution_algorithm assignment.cc camera_motion.cc feature_motion.cc identity_resolver.cc
            identity_tracker.cc view_cut.cc
  ADAPTER identity_resolution_annotator.cc
  LINKS percas opencv_core opencv_imgproc opencv_features2d
  TEST_LIBRARIES percas_synth percas_test_support SQLite::SQLite3 mongo::bson_shared
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor color_annotator geometry_annotator
               primitive_shape_annotator sac_model_annotator shape_annotator flat_object_annotator
               feature_annotator global_feature_annotator)
