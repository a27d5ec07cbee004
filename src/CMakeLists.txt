add_library(percas SHARED
  version.cc
  registry.cc
  engine.cc
  types/scalar_type.cc
  types/numeric_array.cc
  types/type_catalogue.cc
  types/json_visitors.cc
  cas/view.cc
  cas/image.cc
  cas/point_cloud.cc
  cas/depth_cloud.cc
  cas/triangle_mesh.cc
  cas/cas.cc
  annotator/parameter.cc
  annotator/services.cc
  annotator/contract_check.cc
  pipeline/pipeline_loader.cc
  io/pcd_io.cc
  io/pcd_direct_reader.cc
  io/image_io.cc
  io/natural_order.cc
  io/camera_poses.cc
  io/frame_stamp.cc
  io/pcd_source.cc
  io/rgbd_source.cc
  io/frame_source.cc
  io/file_limits.cc
  io/obj_io.cc
  frame_memory.cc
  memory/bson_helpers.cc
  memory/bson_features.cc
  memory/scene_codec.cc
  memory/sqlite_memory.cc
  memory/attribute_blob.cc
  memory/open_memory.cc
  memory/object_attribute.cc
  memory/object_query.cc
  memory/job_queue.cc
  memory/job_worker.cc
  world/semantic_map.cc
  render/overlay.cc
  query/attribute_catalogue.cc
  query/query.cc
  query/spatial_relation.cc
  query/expectations.cc
  query/query_plan.cc
  query/examine.cc
  memory/memory_source.cc
  memory/async_scene_writer.cc
  memory/memory_recorder.cc
  testing/annotator_runner.cc
  ${PROJECT_SOURCE_DIR}/typesystem/builtin_types.cc
)
add_library(percas::percas ALIAS percas)
# A build tree finds the shipped descriptors in the sources (installed: share/percas/pipelines).
set_source_files_properties(pipeline/pipeline_loader.cc PROPERTIES
  COMPILE_DEFINITIONS PERCAS_SOURCE_PIPELINE_DIR="${PROJECT_SOURCE_DIR}/pipelines")
set_target_properties(percas PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME percas
  # The whole public API is exported; plugins see the same symbols.
  CXX_VISIBILITY_PRESET default VISIBILITY_INLINES_HIDDEN OFF)
target_include_directories(percas
  PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/typesystem>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(percas PRIVATE ${PERCAS_WARNINGS})
target_link_libraries(percas
  PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
          percas_pcl Threads::Threads ${CMAKE_DL_LIBS} mongo::bson_shared SQLite::SQLite3)
if(PERCAS_WITH_MONGODB)
  # The MongoDB store is a module loaded on the first mongodb:// open, so that
  # programs not using MongoDB never load libmongoc (src/memory/mongo_module.h).
  target_sources(percas PRIVATE memory/mongo_module_loader.cc)
  target_compile_definitions(percas PRIVATE PERCAS_WITH_MONGODB=1)
  add_library(percas_mongodb MODULE memory/mongo_memory.cc memory/mongo_module_entry.cc)
  target_include_directories(percas_mongodb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(percas_mongodb PRIVATE percas mongo::mongoc_shared mongo::bson_shared)
  target_compile_options(percas_mongodb PRIVATE ${PERCAS_WARNINGS})
  set_target_properties(percas_mongodb PROPERTIES
    PREFIX "" OUTPUT_NAME percas_mongodb
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/percas
    CXX_VISIBILITY_PRESET hidden
    # libpercas one directory up, built and installed.
    INSTALL_RPATH "$ORIGIN/.." BUILD_WITH_INSTALL_RPATH ON)
  install(TARGETS percas_mongodb LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/percas)
else()
  target_compile_definitions(percas PRIVATE PERCAS_WITH_MONGODB=0)
endif()
# PCL headers are the slowest in the build; only pcd_io.cc sees them.
set_source_files_properties(io/pcd_io.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# Entry points every plugin links (see include/percas/plugin.h).
add_library(percas_plugin_entry STATIC plugin_entry.cc)
add_library(percas::plugin_entry ALIAS percas_plugin_entry)
set_target_properties(percas_plugin_entry PROPERTIES EXPORT_NAME plugin_entry)
target_link_libraries(percas_plugin_entry PUBLIC percas)
target_compile_options(percas_plugin_entry PRIVATE ${PERCAS_WARNINGS})

install(TARGETS percas percas_plugin_entry EXPORT percasTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The Prolog front end (KnowledgeBase) in its own library, so that programs
# not asking Prolog queries do not load SWI-Prolog.
if(PERCAS_WITH_PROLOG)
  add_library(percas_prolog SHARED query/knowledge_base.cc)
  target_link_libraries(percas_prolog PUBLIC percas PRIVATE swipl::libswipl)
else()
  add_library(percas_prolog SHARED query/knowledge_base_unavailable.cc)
  target_link_libraries(percas_prolog PUBLIC percas)
endif()
add_library(percas::prolog ALIAS percas_prolog)
target_include_directories(percas_prolog PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(percas_prolog PRIVATE ${PERCAS_WARNINGS})
set_target_properties(percas_prolog PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME prolog CXX_VISIBILITY_PRESET default VISIBILITY_INLINES_HIDDEN OFF
  # libpercas beside it, built and installed; one explicit entry, since
  # CMake's build RUNPATH for it would end in an empty (working-directory) one.
  INSTALL_RPATH "$ORIGIN" BUILD_WITH_INSTALL_RPATH ON)
install(TARGETS percas_prolog EXPORT percasTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
