cmake_minimum_required(VERSION 3.22)
# C is enabled because PCL's and VTK's CMake helpers probe C features.
project(percas VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(PERCAS_WERROR "Treat warnings in percas' own code as errors" OFF)
option(PERCAS_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(PERCAS_BUILD_TESTS "Build the tests" ON)
option(PERCAS_BUILD_BENCHMARKS "Build the benchmarks" ON)
# The embedded SQLite store needs only libbson; MongoDB (fleets) adds libmongoc.
# libFuzzer targets (Clang only; scripts/fuzz.sh): instruments everything
# with coverage, ASan and UBSan. Without it the targets still build, with a
# mutation driver the tests run.
option(PERCAS_FUZZ "Build the fuzz targets with libFuzzer (Clang)" OFF)
option(PERCAS_WITH_MONGODB "Build the MongoDB perceptual-memory store (needs libmongoc)" ON)
# Prolog queries and rule files (percas::prolog); JSON and C++ queries need only core.
option(PERCAS_WITH_PROLOG "Build the Prolog knowledge base (needs SWI-Prolog, swi-prolog-core)" ON)
# percas serve, the web memory browser (needs cpp-httplib, libcpp-httplib-dev).
option(PERCAS_WITH_SERVE "Build percas serve (needs cpp-httplib)" ON)

include(GNUInstallDirs)
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Build-tree layout mirrors the install tree so that plugins are found next to
# libpercas in both (lib/percas/plugins).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(PERCAS_PLUGIN_SUBDIR percas/plugins)
set(PERCAS_PLUGIN_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/${PERCAS_PLUGIN_SUBDIR})

set(PERCAS_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(PERCAS_WERROR)
  list(APPEND PERCAS_WARNINGS -Werror)
endif()
if(PERCAS_SANITIZE)
  # GCC 12 reports false maybe-uninitialized warnings inside libstdc++'s
  # std::regex and std::function when instrumenting; the normal build keeps it.
  list(APPEND PERCAS_WARNINGS -Wno-maybe-uninitialized)
  # Under ASan, Eigen stops trusting glibc's malloc alignment and frees with
  # its own scheme, but Debian's (uninstrumented) PCL allocates the dynamic
  # matrices it hands back with plain malloc. Keep both sides on one scheme.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PERCAS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PERCAS_FUZZ needs Clang (CXX=clang++ CC=clang), found ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- dependencies -----------------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d)
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(bson-1.0 1.17 REQUIRED)
if(PERCAS_WITH_MONGODB)
  find_package(mongoc-1.0 1.17 REQUIRED)
endif()
find_package(SQLite3 REQUIRED)
if(PERCAS_WITH_PROLOG)
  # Debian's swipl.pc names a wrong directory; its CMake package is right.
  find_package(SWIPL 9 REQUIRED CONFIG)
endif()
# PCL's own config drags VTK/Qt include paths into every compile line and
# fails for some language setups, so only the libraries percas uses are found
# by hand and wrapped in an imported target.
include(cmake/FindPclLibraries.cmake)
if(PERCAS_WITH_SERVE)
  # Debian's cpp-httplib is a compiled library: its pkg-config flags carry
  # the feature macros its ABI was built with.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
endif()

if(PERCAS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  include(cmake/PercasTesting.cmake)
endif()

# --- the library, plugins, tools ----------------------------------------------
add_subdirectory(src)
add_subdirectory(synth)
add_subdirectory(annotators)
add_subdirectory(tools)
if(PERCAS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(PERCAS_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(PERCAS_BUILD_TESTS OR PERCAS_FUZZ)
  add_subdirectory(fuzz)
endif()

# --- install: headers, library, plugins, pipelines, CMake package ------------
include(CMakePackageConfigHelpers)
install(DIRECTORY include/percas DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY typesystem/percas DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
install(DIRECTORY pipelines/ DESTINATION ${CMAKE_INSTALL_DATADIR}/percas/pipelines
        FILES_MATCHING PATTERN "*.yaml")
install(EXPORT percasTargets NAMESPACE percas:: FILE percasTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/percas)
configure_package_config_file(cmake/percasConfig.cmake.in
  ${PROJECT_BINARY_DIR}/percasConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/percas)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/percasConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/percasConfig.cmake
              ${PROJECT_BINARY_DIR}/percasConfigVersion.cmake
              cmake/PercasPlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/percas)
