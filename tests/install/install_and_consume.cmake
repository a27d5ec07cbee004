# Installs percas into a scratch prefix, then builds and runs the two
# documented examples against that prefix only (no build-tree paths).
set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})

function(run)
  execute_process(COMMAND ${ARGV} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGV}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

set(flags "")
if(SANITIZE)
  set(flags "-fsanitize=address,undefined")
endif()

run(${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${prefix})
# Installed plugins find the installed libpercas, not the build tree's.
file(GLOB installed_plugins ${prefix}/lib*/percas/plugins/percas_*.so ${prefix}/lib/*/percas/plugins/percas_*.so)
list(LENGTH installed_plugins plugin_count)
if(plugin_count LESS 10)
  message(FATAL_ERROR "only ${plugin_count} plugins were installed: ${installed_plugins}")
endif()
foreach(plugin ${installed_plugins})
  execute_process(COMMAND readelf -d ${plugin} OUTPUT_VARIABLE dynamic)
  if(dynamic MATCHES "${BINARY_DIR}")
    message(FATAL_ERROR "${plugin} keeps a RUNPATH into the build tree:\n${dynamic}")
  endif()
endforeach()
# No RUNPATH, built or installed, has an empty entry: the loader would read
# it as the working directory and load a library dropped there.
file(GLOB built ${BINARY_DIR}/bin/* ${BINARY_DIR}/lib/*.so ${BINARY_DIR}/lib/percas/plugins/*.so)
file(GLOB installed_bins ${prefix}/bin/*)
foreach(binary ${built} ${installed_bins} ${installed_plugins})
  if(IS_DIRECTORY ${binary})
    continue()
  endif()
  execute_process(COMMAND readelf -d ${binary} OUTPUT_VARIABLE dynamic ERROR_QUIET)
  string(REGEX MATCH "R(UN)?PATH\\)[^[]*\\[([^]]*)\\]" found "${dynamic}")
  if(found)
    set(path "${CMAKE_MATCH_2}")
    if(path MATCHES "^:" OR path MATCHES ":$" OR path MATCHES "::")
      message(FATAL_ERROR "${binary} has an empty RUNPATH entry (the working directory): ${path}")
    endif()
  endif()
endforeach()
foreach(example plugin consumer)
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/docs/examples/${example} -B ${WORK_DIR}/${example}
      -G ${GENERATOR} -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_FLAGS=${flags}
      -DCMAKE_EXE_LINKER_FLAGS=${flags} -DCMAKE_MODULE_LINKER_FLAGS=${flags})
  run(${CMAKE_COMMAND} --build ${WORK_DIR}/${example})
endforeach()

# The example plugin's own tests use the installed testing harness, and its
# CMake registers them with the plugin path set: a bare ctest passes.
get_filename_component(cmake_bin ${CMAKE_COMMAND} DIRECTORY)
run(${CMAKE_COMMAND} -E env PERCAS_PLUGIN_PATH= ${cmake_bin}/ctest --test-dir ${WORK_DIR}/plugin --output-on-failure)
if(NOT last_output MATCHES "100% tests passed")
  message(FATAL_ERROR "the example plugin's tests did not all pass:\n${last_output}")
endif()
# The consumer finds the installed PointCounter beside the installed
# libpercas and the example plugin on PERCAS_PLUGIN_PATH.
run(${CMAKE_COMMAND} -E env PERCAS_PLUGIN_PATH=${WORK_DIR}/plugin ${WORK_DIR}/consumer/percas_consumer)
if(NOT last_output MATCHES "\"in_range\":1200" OR NOT last_output MATCHES "median_depth=1.25" OR
   NOT last_output MATCHES "plane_distance=1.25 role=" OR
   NOT last_output MATCHES "detect red cylinder: 1 object\\(s\\), first mug-1")
  message(FATAL_ERROR "unexpected consumer output:\n${last_output}")
endif()
# The installed CLI works from the prefix too.
run(${prefix}/bin/percas validate ${prefix}/share/percas/pipelines/default.yaml)
# ... and resolves a shipped descriptor by its name, from the installation.
run(${CMAKE_COMMAND} -E env PERCAS_PLUGIN_PATH= ${prefix}/bin/percas validate tabletop)
if(NOT last_output MATCHES "tabletop: ok")
  message(FATAL_ERROR "percas validate tabletop did not find the shipped descriptor:\n${last_output}")
endif()
message(STATUS "consumer said: ${last_output}")
