#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "percas/error.h"
#include "scene_generator.h"

namespace percas::cli {

int Synth(const SynthArguments& args) {
  if (args.min_objects > args.max_objects) {
    throw ConfigError("--min-objects (" + std::to_string(args.min_objects) + ") is above --max-objects (" +
                      std::to_string(args.max_objects) + ")");
  }
  namespace fs = std::filesystem;
  // poses.txt is appended frame by frame: start from empty ones.
  for (const char* sub : {"pcd", "rgbd"}) fs::remove(fs::path(args.out) / sub / "poses.txt");
  synth::GeneratorOptions options;
  options.width = args.width;
  options.height = args.height;
  options.min_objects = args.min_objects;
  options.max_objects = args.max_objects;
  options.include_flat = !args.no_flat;
  std::size_t objects = 0;
  for (int i = 0; i < args.frames; ++i) {
    const auto frame = synth::Render(synth::RandomScene(args.seed + static_cast<std::uint64_t>(i), options));
    char stem[32];
    std::snprintf(stem, sizeof stem, "scene_%05d", i);
    synth::WriteFrame(args.out, stem, frame);
    objects += frame.objects.size();
  }
  std::printf("wrote %d frames (%zu objects) to %s: pcd/, rgbd/, labels/, truth/, semantic_maps/\n", args.frames, objects,
              args.out.c_str());
  return kExitOk;
}

}  // namespace percas::cli
