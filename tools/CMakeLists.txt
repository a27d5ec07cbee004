add_executable(percas_cli percas/main.cc percas/describe.cc percas/run.cc)
set_target_properties(percas_cli PROPERTIES OUTPUT_NAME percas)
target_link_libraries(percas_cli PRIVATE percas CLI11::CLI11)
target_compile_options(percas_cli PRIVATE ${PERCAS_WARNINGS})
# Installed beside libpercas' lib dir, found through the usual RPATH.
set_target_properties(percas_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_executable(percas_example_scene example_scene/main.cc)
set_target_properties(percas_example_scene PROPERTIES OUTPUT_NAME percas-example-scene
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(percas_example_scene PRIVATE percas CLI11::CLI11)
target_compile_options(percas_example_scene PRIVATE ${PERCAS_WARNINGS})

install(TARGETS percas_cli percas_example_scene RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
