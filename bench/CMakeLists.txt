find_package(benchmark REQUIRED)
add_executable(percas_bench_io io_bench.cc)
target_link_libraries(percas_bench_io PRIVATE percas benchmark::benchmark)
target_compile_options(percas_bench_io PRIVATE ${PERCAS_WARNINGS})

# A CLI benchmark that runs the shipped pipelines: it needs their plugins.
function(percas_add_pipeline_bench name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE percas percas_synth CLI11::CLI11 ${ARGN})
  target_compile_definitions(${name} PRIVATE PERCAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${name} PRIVATE ${PERCAS_WARNINGS})
  add_dependencies(${name} normal_estimator plane_annotator cluster_extractor color_annotator
                   geometry_annotator primitive_shape_annotator sac_model_annotator shape_annotator
                   flat_object_annotator feature_annotator global_feature_annotator identity_resolution)
endfunction()

percas_add_pipeline_bench(percas_bench_tabletop tabletop_bench.cc)
percas_add_pipeline_bench(percas_bench_memory_cost memory_cost_bench.cc)
percas_add_pipeline_bench(percas_bench_identity identity_bench.cc identity_resolution_algorithm)

add_executable(percas_bench_memory memory_bench.cc)
target_link_libraries(percas_bench_memory PRIVATE percas percas_synth benchmark::benchmark)
target_compile_options(percas_bench_memory PRIVATE ${PERCAS_WARNINGS})
