# Fuzz targets (docs/reliability.md). Each <name>_fuzz.cc defines
# LLVMFuzzerTestOneInput. With PERCAS_FUZZ=ON (Clang) they link libFuzzer
# and everything is built with ASan/UBSan and coverage (scripts/fuzz.sh);
# otherwise they link standalone_main.cc, a fixed-seed mutation driver that
# the test suite runs on every target so that none can rot.
add_library(percas_fuzz_support STATIC fuzz_support.cc)
target_link_libraries(percas_fuzz_support PUBLIC percas)
target_include_directories(percas_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(percas_fuzz_support PRIVATE ${PERCAS_WARNINGS})

if(NOT PERCAS_FUZZ)
  add_library(percas_fuzz_standalone_main STATIC standalone_main.cc)
  target_compile_options(percas_fuzz_standalone_main PRIVATE ${PERCAS_WARNINGS})
endif()

get_property(_plugins GLOBAL PROPERTY PERCAS_SHIPPED_PLUGINS)
set(PERCAS_FUZZ_TARGETS pcd rgbd pipeline semantic_map scene_import obj model_library frame_json attribute_blob)
foreach(t ${PERCAS_FUZZ_TARGETS})
  set(exe percas_fuzz_${t})
  add_executable(${exe} ${t}_fuzz.cc)
  target_link_libraries(${exe} PRIVATE percas_fuzz_support)
  target_compile_options(${exe} PRIVATE ${PERCAS_WARNINGS})
  if(PERCAS_FUZZ)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    target_link_libraries(${exe} PRIVATE percas_fuzz_standalone_main)
  endif()
endforeach()
target_link_libraries(percas_fuzz_model_library PRIVATE psorr_algorithm)
target_link_libraries(percas_fuzz_frame_json PRIVATE percas_cli_output)
# The blob codec is internal to libpercas (its symbols are exported).
target_include_directories(percas_fuzz_attribute_blob PRIVATE ${PROJECT_SOURCE_DIR}/src)
# Descriptors are validated against the shipped plugins' declarations.
add_dependencies(percas_fuzz_pipeline ${_plugins})

add_executable(percas_fuzz_seeds write_seeds.cc)
target_link_libraries(percas_fuzz_seeds PRIVATE percas_fuzz_support psorr_algorithm percas_cli_output)
target_include_directories(percas_fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(percas_fuzz_seeds PRIVATE ${PERCAS_WARNINGS})
if(PERCAS_FUZZ)
  target_link_options(percas_fuzz_seeds PRIVATE -fsanitize=address,undefined)
endif()

if(PERCAS_BUILD_TESTS AND NOT PERCAS_FUZZ)
  set(_seeds ${PROJECT_BINARY_DIR}/fuzz-seeds)
  add_test(NAME fuzz_seeds COMMAND percas_fuzz_seeds ${_seeds} ${PROJECT_SOURCE_DIR})
  set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds)
  foreach(t ${PERCAS_FUZZ_TARGETS})
    # 10^4 mutated inputs each (the issue's floor for a CI run), from a
    # fixed seed: a failure repeats, and its input is written beside.
    add_test(NAME fuzz_smoke.${t} COMMAND percas_fuzz_${t} --runs 10000 --seed 1 ${_seeds}/${t}
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(fuzz_smoke.${t} PROPERTIES FIXTURES_REQUIRED fuzz_seeds TIMEOUT 600
                         ENVIRONMENT "PERCAS_PLUGIN_PATH=")
  endforeach()
endif()
