# The algorithm is a plain library so that it is testable without the framework.
add_library(point_counter_algorithm STATIC point_counter.cc)
target_link_libraries(point_counter_algorithm PUBLIC percas)
target_compile_options(point_counter_algorithm PRIVATE ${PERCAS_WARNINGS})

percas_add_plugin(point_counter SOURCES point_counter_annotator.cc
                  LIBRARIES point_counter_algorithm)
target_compile_options(point_counter PRIVATE ${PERCAS_WARNINGS})

if(PERCAS_BUILD_TESTS)
  percas_add_test(point_counter_test test/point_counter_test.cc LIBRARIES point_counter_algorithm)
  add_dependencies(point_counter_test point_counter)
endif()
