# Test plugins live outside the default plugin directory: tests load them by path.
set(_dir ${PROJECT_BINARY_DIR}/test-plugins)
function(percas_test_plugin name subdir)
  percas_add_plugin(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_dir}/${subdir})
  target_compile_options(${name} PRIVATE ${PERCAS_WARNINGS})
endfunction()

percas_test_plugin(test_annotators good SOURCES test_annotators.cc)
percas_test_plugin(twin_a twins SOURCES twin.cc)
percas_test_plugin(twin_b twins SOURCES twin.cc)
percas_test_plugin(bad_default bad SOURCES bad_default.cc)

# Built like any plugin (the prebuilt entry library of this build), but its
# own sources see headers of another ABI number.
percas_test_plugin(wrong_abi abi SOURCES twin.cc)
target_compile_definitions(wrong_abi PRIVATE PERCAS_ABI_VERSION=999)

add_library(not_a_plugin MODULE not_a_plugin.cc)
set_target_properties(not_a_plugin PROPERTIES PREFIX "" OUTPUT_NAME percas_not_a_plugin
  LIBRARY_OUTPUT_DIRECTORY ${_dir}/foreign)

add_custom_target(percas_test_plugins DEPENDS test_annotators twin_a twin_b bad_default wrong_abi not_a_plugin)
