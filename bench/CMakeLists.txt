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
percas_add_pipeline_bench(percas_bench_graph_cut graph_cut_bench.cc)
add_dependencies(percas_bench_graph_cut graph_cut_color_segmentation)

add_executable(percas_bench_memory memory_bench.cc)
target_link_libraries(percas_bench_memory PRIVATE percas percas_synth benchmark::benchmark)
target_compile_options(percas_bench_memory PRIVATE ${PERCAS_WARNINGS})

# PSORR against PCL's ObjRecRANSAC; the latter's header lives in orr_baseline.cc only.
add_executable(percas_bench_psorr psorr_bench.cc orr_baseline.cc)
find_library(PCL_recognition_LIBRARY NAMES pcl_recognition REQUIRED)
target_link_libraries(percas_bench_psorr PRIVATE percas percas_synth psorr_algorithm normal_estimation CLI11::CLI11
                      percas_pcl ${PCL_recognition_LIBRARY})
target_compile_definitions(percas_bench_psorr PRIVATE PERCAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(percas_bench_psorr PRIVATE ${PERCAS_WARNINGS})
# GCC 12 reports a false -Warray-bounds inside Eigen's umeyama, which PCL's
# trimmed_icp.h instantiates; only this file sees that header.
set_source_files_properties(orr_baseline.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON COMPILE_OPTIONS -Wno-array-bounds)

# Real labelled frames, percas's CLI beside the PCL reference program, both end to end.
add_executable(percas_bench_real real_segmentation_bench.cc)
target_link_libraries(percas_bench_real PRIVATE percas CLI11::CLI11)
target_compile_definitions(percas_bench_real PRIVATE PERCAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           PERCAS_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_compile_options(percas_bench_real PRIVATE ${PERCAS_WARNINGS})
add_dependencies(percas_bench_real percas_cli)

# detect on the embedded store, by memory size (docs/queries.md).
add_executable(percas_bench_query query_bench.cc)
target_link_libraries(percas_bench_query PRIVATE percas percas_prolog CLI11::CLI11)
target_compile_options(percas_bench_query PRIVATE ${PERCAS_WARNINGS})

add_executable(percas_bench_jobs jobs_bench.cc)
target_link_libraries(percas_bench_jobs PRIVATE percas CLI11::CLI11)
target_compile_options(percas_bench_jobs PRIVATE ${PERCAS_WARNINGS})

# Overlays, --overlay in a run and percas serve's API over real HTTP.
if(PERCAS_WITH_SERVE)
  percas_add_pipeline_bench(percas_bench_pictures pictures_bench.cc PkgConfig::HTTPLIB)
  target_compile_definitions(percas_bench_pictures PRIVATE PERCAS_CLI="$<TARGET_FILE:percas_cli>")
  add_dependencies(percas_bench_pictures percas_cli graph_cut_color_segmentation)
endif()

# First sighting to asynchronous PSORR result, a worker beside the loop (docs/workers.md).
add_executable(percas_bench_async_latency async_latency_bench.cc)
target_link_libraries(percas_bench_async_latency PRIVATE percas CLI11::CLI11)
target_compile_definitions(percas_bench_async_latency PRIVATE PERCAS_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_compile_options(percas_bench_async_latency PRIVATE ${PERCAS_WARNINGS})
add_dependencies(percas_bench_async_latency percas_cli psorr geometry_annotator identity_resolution normal_estimator
                 plane_annotator cluster_extractor)
