# An annotator plugin built out of tree against an installed percas.
cmake_minimum_required(VERSION 3.22)
project(depth_statistics LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(percas 0.1 REQUIRED)

# The algorithm: a plain function, testable without the framework.
add_library(depth_statistics_algorithm STATIC depth_statistics.cc)
set_target_properties(depth_statistics_algorithm PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(depth_statistics_algorithm PUBLIC percas::percas)

# The plugin: percas_depth_statistics.so, put its directory on PERCAS_PLUGIN_PATH.
percas_add_plugin(depth_statistics SOURCES depth_statistics_annotator.cc
                  LIBRARIES depth_statistics_algorithm)

find_package(GTest REQUIRED)
add_executable(depth_statistics_test depth_statistics_test.cc)
target_link_libraries(depth_statistics_test PRIVATE depth_statistics_algorithm GTest::gtest_main)
# The tests find the plugin by its registered name: point them at its directory.
enable_testing()
include(GoogleTest)
gtest_discover_tests(depth_statistics_test
  PROPERTIES ENVIRONMENT "PERCAS_PLUGIN_PATH=$<TARGET_FILE_DIR:depth_statistics>")
