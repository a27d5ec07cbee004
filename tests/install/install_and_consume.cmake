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
foreach(example plugin consumer)
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/docs/examples/${example} -B ${WORK_DIR}/${example}
      -G ${GENERATOR} -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_FLAGS=${flags}
      -DCMAKE_EXE_LINKER_FLAGS=${flags} -DCMAKE_MODULE_LINKER_FLAGS=${flags})
  run(${CMAKE_COMMAND} --build ${WORK_DIR}/${example})
endforeach()

# The example plugin's own tests use the installed testing harness.
run(${CMAKE_COMMAND} -E env PERCAS_PLUGIN_PATH=${WORK_DIR}/plugin ${WORK_DIR}/plugin/depth_statistics_test)
# The consumer finds the installed PointCounter beside the installed
# libpercas and the example plugin on PERCAS_PLUGIN_PATH.
run(${CMAKE_COMMAND} -E env PERCAS_PLUGIN_PATH=${WORK_DIR}/plugin ${WORK_DIR}/consumer/percas_consumer)
if(NOT last_output MATCHES "in_range=1200 of 1200" OR NOT last_output MATCHES "median_depth=1.25")
  message(FATAL_ERROR "unexpected consumer output:\n${last_output}")
endif()
# The installed CLI works from the prefix too.
run(${prefix}/bin/percas validate ${prefix}/share/percas/pipelines/default.yaml)
message(STATUS "consumer said: ${last_output}")
