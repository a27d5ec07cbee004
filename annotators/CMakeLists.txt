include(${PROJECT_SOURCE_DIR}/cmake/PercasPlugin.cmake)

# percas_annotator(<plugin> [ALGORITHM <lib> <sources...>] ADAPTER <sources...>
#                  [LINKS <libs...>] [TEST_LIBRARIES <libs...>] [TEST_PLUGINS <plugins...>])
# One folder's three parts: the algorithm as a static library (testable
# without the framework), the plugin adapter, and test/<plugin>_test.cc.
function(percas_annotator plugin)
  cmake_parse_arguments(ARG "" "" "ALGORITHM;ADAPTER;LINKS;TEST_LIBRARIES;TEST_PLUGINS" ${ARGN})
  if(ARG_ALGORITHM)
    list(POP_FRONT ARG_ALGORITHM algorithm)
    add_library(${algorithm} STATIC ${ARG_ALGORITHM})
    # Headers of another folder are included by their path ("common/union_find.h");
    # a folder's own by name.
    target_include_directories(${algorithm} PUBLIC ${PROJECT_SOURCE_DIR}/annotators)
    target_link_libraries(${algorithm} PUBLIC ${ARG_LINKS})
    target_compile_options(${algorithm} PRIVATE ${PERCAS_WARNINGS})
  else()
    # An adapter over what the framework provides (the semantic map): no
    # algorithm of its own.
    set(algorithm ${ARG_LINKS})
  endif()
  percas_add_plugin(${plugin} SOURCES ${ARG_ADAPTER} LIBRARIES ${algorithm})
  target_compile_options(${plugin} PRIVATE ${PERCAS_WARNINGS})
  # Installed as a target. Its RUNPATH is relative (lib/percas/plugins ->
  # lib) and the same in the build tree, where CMake would otherwise pad the
  # build RUNPATH with an empty entry, i.e. the working directory.
  set_target_properties(${plugin} PROPERTIES INSTALL_RPATH "$ORIGIN/../.." BUILD_WITH_INSTALL_RPATH ON)
  install(TARGETS ${plugin} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/${PERCAS_PLUGIN_SUBDIR})
  set_property(GLOBAL APPEND PROPERTY PERCAS_SHIPPED_PLUGINS ${plugin})
  if(PERCAS_BUILD_TESTS)
    percas_add_test(${plugin}_test test/${plugin}_test.cc LIBRARIES ${algorithm} ${ARG_TEST_LIBRARIES})
    add_dependencies(${plugin}_test ${plugin} ${ARG_TEST_PLUGINS})
  endif()
endfunction()

# One folder per plugin: thin adapter + pure algorithm + tests.
add_subdirectory(common)
add_subdirectory(point_counter)
add_subdirectory(normal_estimator)
add_subdirectory(plane_annotator)
add_subdirectory(cluster_extractor)
add_subdirectory(color_annotator)
add_subdirectory(graph_cut_color_segmentation)
add_subdirectory(geometry_annotator)
add_subdirectory(primitive_shape_annotator)
add_subdirectory(sac_model_annotator)
add_subdirectory(shape_annotator)
add_subdirectory(flat_object_annotator)
add_subdirectory(feature_annotator)
add_subdirectory(global_feature_annotator)
add_subdirectory(semantic_location_annotator)
add_subdirectory(identity_resolution)
add_subdirectory(psorr)


