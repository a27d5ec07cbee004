# Real sensor data shared by the team (never copied into the repository);
# tests that need it skip when it is absent.
set(PERCAS_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Directory holding real/ and models/ test data")

# percas_add_test(<name> <sources...> [LIBRARIES <libs...>])
function(percas_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBRARIES" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE percas percas_test_support GTest::gtest GTest::gtest_main
                        ${ARG_LIBRARIES})
  target_compile_options(${name} PRIVATE ${PERCAS_WARNINGS})
  if(TARGET percas_mongodb)
    add_dependencies(${name} percas_mongodb)  # loaded at run time, not linked
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "PERCAS_PLUGIN_PATH=" ENVIRONMENT_MODIFICATION "PERCAS_CHECK_CONTRACTS=set:1")
endfunction()
