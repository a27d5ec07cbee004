add_library(percas_test_support STATIC support/test_support.cc)
target_link_libraries(percas_test_support PUBLIC percas GTest::gtest)
target_include_directories(percas_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(percas_test_support PUBLIC
  PERCAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PERCAS_BINARY_DIR="${PROJECT_BINARY_DIR}"
  PERCAS_SHARED_DATA_DIR="${PERCAS_SHARED_DATA_DIR}"
  PERCAS_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/test-plugins")
target_compile_options(percas_test_support PRIVATE ${PERCAS_WARNINGS})
