include(${PROJECT_SOURCE_DIR}/cmake/PercasPlugin.cmake)

# One folder per plugin: thin adapter + pure algorithm + tests.
add_subdirectory(common)
add_subdirectory(point_counter)
add_subdirectory(normal_estimator)
add_subdirectory(plane_annotator)
add_subdirectory(cluster_extractor)
add_subdirectory(color_annotator)
add_subdirectory(geometry_annotator)

install(DIRECTORY ${PERCAS_PLUGIN_OUTPUT_DIRECTORY}/
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/${PERCAS_PLUGIN_SUBDIR}
        FILES_MATCHING PATTERN "percas_*.so")
