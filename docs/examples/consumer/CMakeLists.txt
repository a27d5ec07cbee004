# A robot executive that links percas: the smallest complete consumer.
cmake_minimum_required(VERSION 3.22)
project(percas_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(percas 0.1 REQUIRED)
add_executable(percas_consumer main.cc)
target_link_libraries(percas_consumer PRIVATE percas::percas)
# Reads the example plugin's type typed, through its header.
target_include_directories(percas_consumer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../plugin)
