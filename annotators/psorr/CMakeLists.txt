# PSORR (primitive-shape object recognition): the algorithm so far, without
# its plugin adapter (see issue 6 and docs/psorr.md).
add_library(psorr_algorithm STATIC oriented_box.cc primitive_decomposition.cc recognition.cc model_io.cc)
target_include_directories(psorr_algorithm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(psorr_algorithm PUBLIC percas Eigen3::Eigen)
target_compile_options(psorr_algorithm PRIVATE ${PERCAS_WARNINGS})
if(PERCAS_BUILD_TESTS)
  percas_add_test(psorr_test test/psorr_test.cc LIBRARIES psorr_algorithm)
endif()
