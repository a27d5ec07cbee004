# PSORR (primitive-shape object recognition, docs/psorr.md): the algorithm
# as a library (also used by `percas model`), the plugin and its tests.
percas_annotator(psorr
  ALGORITHM psorr_algorithm oriented_box.cc primitive_decomposition.cc model_library.cc sensor_view.cc
            recognition.cc segment_recognition.cc model_io.cc
  ADAPTER psorr_annotator.cc
  LINKS percas Eigen3::Eigen
  TEST_LIBRARIES percas_synth nlohmann_json::nlohmann_json
  TEST_PLUGINS normal_estimator plane_annotator cluster_extractor)
