find_package(benchmark REQUIRED)
add_executable(percas_bench_io io_bench.cc)
target_link_libraries(percas_bench_io PRIVATE percas benchmark::benchmark)
target_compile_options(percas_bench_io PRIVATE ${PERCAS_WARNINGS})

add_executable(percas_bench_tabletop tabletop_bench.cc)
target_link_libraries(percas_bench_tabletop PRIVATE percas percas_synth CLI11::CLI11)
target_compile_definitions(percas_bench_tabletop PRIVATE PERCAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(percas_bench_tabletop PRIVATE ${PERCAS_WARNINGS})
# It runs the shipped plugins.
add_dependencies(percas_bench_tabletop normal_estimator plane_annotator cluster_extractor color_annotator
                 geometry_annotator primitive_shape_annotator sac_model_annotator shape_annotator
                 flat_object_annotator feature_annotator global_feature_annotator)

add_executable(percas_bench_memory memory_bench.cc)
target_link_libraries(percas_bench_memory PRIVATE percas percas_synth benchmark::benchmark)
target_compile_options(percas_bench_memory PRIVATE ${PERCAS_WARNINGS})

add_executable(percas_bench_memory_cost memory_cost_bench.cc)
target_link_libraries(percas_bench_memory_cost PRIVATE percas percas_synth CLI11::CLI11)
target_compile_definitions(percas_bench_memory_cost PRIVATE PERCAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(percas_bench_memory_cost PRIVATE ${PERCAS_WARNINGS})
add_dependencies(percas_bench_memory_cost normal_estimator plane_annotator cluster_extractor color_annotator
                 geometry_annotator primitive_shape_annotator sac_model_annotator shape_annotator
                 flat_object_annotator feature_annotator global_feature_annotator)

add_executable(percas_bench_identity identity_bench.cc)
target_link_libraries(percas_bench_identity PRIVATE percas percas_synth identity_resolution_algorithm CLI11::CLI11)
target_compile_definitions(percas_bench_identity PRIVATE PERCAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(percas_bench_identity PRIVATE ${PERCAS_WARNINGS})
add_dependencies(percas_bench_identity normal_estimator plane_annotator cluster_extractor color_annotator
                 geometry_annotator primitive_shape_annotator sac_model_annotator shape_annotator
                 flat_object_annotator feature_annotator global_feature_annotator identity_resolution)
