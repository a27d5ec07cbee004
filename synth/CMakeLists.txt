# The scene generator as a library of its own (headers under percas/synth/):
# sampling and rendering (scene_generator.cc), ground-truth writing
# (truth_writer.cc), scoring against truth (scoring.cc) and model objects.
# `percas synth`, the tests and the benchmarks depend on it; annotators do not.
add_library(percas_synth STATIC src/scene_generator.cc src/truth_writer.cc src/scoring.cc src/model_objects.cc)
target_include_directories(percas_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(percas_synth PUBLIC percas PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(percas_synth PRIVATE ${PERCAS_WARNINGS})
