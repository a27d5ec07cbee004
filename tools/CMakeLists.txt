# The CLI's JSON-lines and mask output: a library of its own so that its
# tests link it without the CLI's main.
add_library(percas_cli_output STATIC percas/frame_json.cc)
target_link_libraries(percas_cli_output PUBLIC percas PRIVATE nlohmann_json::nlohmann_json opencv_imgcodecs opencv_core)
target_include_directories(percas_cli_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(percas_cli_output PRIVATE ${PERCAS_WARNINGS})

add_executable(percas_cli percas/main.cc percas/describe.cc percas/run.cc percas/synth.cc percas/memory.cc
                          percas/model.cc percas/query.cc percas/colormodel.cc percas/worker.cc
                          percas/render.cc percas/report.cc percas/memory_browser.cc percas/picture_writer.cc
                          ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc)
# The browser's page is built into the binary (cmake/EmbedWebAssets.cmake).
set(_web ${CMAKE_CURRENT_SOURCE_DIR}/percas/web)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${_web} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedWebAssets.cmake
  DEPENDS ${_web}/index.html ${_web}/app.js ${_web}/style.css ${PROJECT_SOURCE_DIR}/cmake/EmbedWebAssets.cmake
  COMMENT "Embedding the memory browser's page")
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
if(TARGET percas_mongodb)
  add_dependencies(percas_cli percas_mongodb)  # loaded at run time, not linked
endif()
target_include_directories(percas_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/percas)
if(PERCAS_WITH_SERVE)
  target_sources(percas_cli PRIVATE percas/serve.cc)
  target_link_libraries(percas_cli PRIVATE PkgConfig::HTTPLIB)
  # httplib.h is heavy: only serve.cc includes it.
  set_source_files_properties(percas/serve.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
else()
  target_sources(percas_cli PRIVATE percas/serve_unavailable.cc)
endif()
set_target_properties(percas_cli PROPERTIES OUTPUT_NAME percas)
target_link_libraries(percas_cli PRIVATE percas percas_prolog nlohmann_json::nlohmann_json percas_cli_output percas_synth psorr_algorithm graph_cut_color yaml-cpp CLI11::CLI11
                                         opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_options(percas_cli PRIVATE ${PERCAS_WARNINGS})
# libpercas beside it, relative: bin/ -> lib (installed; the build tree has
# the same layout). One RUNPATH for both, so CMake adds no padding entry
# (an empty one means the working directory).
set_target_properties(percas_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};$ORIGIN/../lib"
                                            BUILD_WITH_INSTALL_RPATH ON)

install(TARGETS percas_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
