# The synthetic tabletop generator: used by `percas synth`, tests and benchmarks.
add_library(percas_synth STATIC synth/scene_generator.cc synth/model_objects.cc)
target_include_directories(percas_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/synth)
target_link_libraries(percas_synth PUBLIC percas PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(percas_synth PRIVATE ${PERCAS_WARNINGS})

add_executable(percas_cli percas/main.cc percas/describe.cc percas/run.cc percas/synth.cc percas/memory.cc
                          percas/model.cc percas/colormodel.cc)
set_target_properties(percas_cli PROPERTIES OUTPUT_NAME percas)
target_link_libraries(percas_cli PRIVATE percas percas_synth psorr_algorithm graph_cut_color yaml-cpp CLI11::CLI11)
target_compile_options(percas_cli PRIVATE ${PERCAS_WARNINGS})
# Installed beside libpercas' lib dir, found through the usual RPATH.
set_target_properties(percas_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

install(TARGETS percas_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
