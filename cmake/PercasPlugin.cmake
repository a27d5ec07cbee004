# percas_add_plugin(<name> SOURCES <files...> [LIBRARIES <libs...>])
#
# Builds an annotator plugin: a MODULE library named percas_<name>.so that links
# libpercas and the plugin entry point (percas_plugin_abi_version /
# percas_plugin_register). Install it into ${PERCAS_PLUGIN_INSTALL_DIR} or put
# its directory on PERCAS_PLUGIN_PATH.
function(percas_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_library(${name} MODULE ${ARG_SOURCES})
  if(TARGET percas::percas)
    set(_core percas::percas percas::plugin_entry)
  else()
    set(_core percas percas_plugin_entry)
  endif()
  target_link_libraries(${name} PRIVATE ${_core} ${ARG_LIBRARIES})
  set_target_properties(${name} PROPERTIES PREFIX "" OUTPUT_NAME "percas_${name}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(DEFINED PERCAS_PLUGIN_OUTPUT_DIRECTORY)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PERCAS_PLUGIN_OUTPUT_DIRECTORY})
  endif()
endfunction()
