add_library(percas_test_support STATIC support/test_support.cc)
target_link_libraries(percas_test_support PUBLIC percas GTest::gtest)
target_include_directories(percas_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(percas_test_support PUBLIC
  PERCAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PERCAS_BINARY_DIR="${PROJECT_BINARY_DIR}"
  PERCAS_SHARED_DATA_DIR="${PERCAS_SHARED_DATA_DIR}"
  PERCAS_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/test-plugins")
target_compile_options(percas_test_support PRIVATE ${PERCAS_WARNINGS})

add_subdirectory(plugins)

set(_needs_plugins percas_test_plugins point_counter)
percas_add_test(type_system_test types/type_system_test.cc)
percas_add_test(catalogue_test types/catalogue_test.cc)
percas_add_test(cas_test cas/cas_test.cc)
percas_add_test(depth_cloud_test cas/depth_cloud_test.cc)
percas_add_test(plugin_loading_test registry/plugin_loading_test.cc)
percas_add_test(pipeline_loader_test pipeline/pipeline_loader_test.cc)
percas_add_test(engine_test engine/engine_test.cc)
percas_add_test(pcd_io_test io/pcd_io_test.cc)
# The PCD header checks are internal (src/io/pcd_direct_reader.h) and tested directly.
target_include_directories(pcd_io_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
percas_add_test(frame_sources_test io/frame_sources_test.cc)
percas_add_test(obj_io_test io/obj_io_test.cc)
percas_add_test(frame_json_test cli/frame_json_test.cc LIBRARIES percas_cli_output nlohmann_json::nlohmann_json opencv_imgcodecs)
percas_add_test(scene_generator_test synth/scene_generator_test.cc LIBRARIES percas_synth nlohmann_json::nlohmann_json)
percas_add_test(overlay_test render/overlay_test.cc LIBRARIES percas_synth)
add_dependencies(overlay_test ${_needs_plugins})
percas_add_test(pictures_cli_test cli/pictures_cli_test.cc LIBRARIES nlohmann_json::nlohmann_json opencv_imgcodecs opencv_core)
add_dependencies(pictures_cli_test ${_needs_plugins} percas_cli)
if(PERCAS_WITH_SERVE)
  percas_add_test(serve_test cli/serve_test.cc LIBRARIES nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc
                  opencv_core PkgConfig::HTTPLIB)
  add_dependencies(serve_test ${_needs_plugins} percas_cli)
endif()
percas_add_test(cli_test cli/cli_test.cc LIBRARIES nlohmann_json::nlohmann_json point_counter_algorithm opencv_imgcodecs)
foreach(t catalogue_test plugin_loading_test pipeline_loader_test engine_test cli_test)
  add_dependencies(${t} ${_needs_plugins})
endforeach()
add_dependencies(cli_test percas_cli)

# Installs the project into a scratch prefix and builds the example
# consumer and the out-of-tree plugin against it, as a user would.
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${PROJECT_BINARY_DIR}/install-test -DGENERATOR=${CMAKE_GENERATOR}
    -DSANITIZE=${PERCAS_SANITIZE}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/install_and_consume.cmake)
set_tests_properties(install_and_consume PROPERTIES TIMEOUT 600 ENVIRONMENT "PERCAS_PLUGIN_PATH=")

percas_add_test(scene_codec_test memory/scene_codec_test.cc)
add_dependencies(scene_codec_test ${_needs_plugins})
percas_add_test(sqlite_memory_test memory/sqlite_memory_test.cc LIBRARIES SQLite::SQLite3)
percas_add_test(attribute_blob_test memory/attribute_blob_test.cc)
target_include_directories(attribute_blob_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
percas_add_test(semantic_map_test world/semantic_map_test.cc)
percas_add_test(job_queue_test worker/job_queue_test.cc)
add_dependencies(job_queue_test ${_needs_plugins})
percas_add_test(worker_cli_test worker/worker_cli_test.cc LIBRARIES nlohmann_json::nlohmann_json)
add_dependencies(worker_cli_test ${_needs_plugins} percas_cli)
percas_add_test(query_test query/query_test.cc LIBRARIES SQLite::SQLite3 mongo::bson_shared nlohmann_json::nlohmann_json)
add_dependencies(query_test ${_needs_plugins} percas_cli)
percas_add_test(spatial_query_test query/spatial_query_test.cc LIBRARIES nlohmann_json::nlohmann_json)
add_dependencies(spatial_query_test ${_needs_plugins} percas_cli)
percas_add_test(knowledge_base_test query/knowledge_base_test.cc LIBRARIES percas_prolog nlohmann_json::nlohmann_json)
add_dependencies(knowledge_base_test ${_needs_plugins} percas_cli)
percas_add_test(examine_test query/examine_test.cc LIBRARIES nlohmann_json::nlohmann_json)
add_dependencies(examine_test ${_needs_plugins} percas_cli)
add_dependencies(sqlite_memory_test ${_needs_plugins} percas_cli)
if(PERCAS_WITH_MONGODB)
  percas_add_test(mongo_memory_test memory/mongo_memory_test.cc)
  add_dependencies(mongo_memory_test ${_needs_plugins} percas_cli)
endif()
