#include <cstdio>
#include <filesystem>
#include <fstream>

#include "commands.h"
#include "percas/error.h"
#include "percas/io/obj_io.h"
#include "percas/synth/scene_generator.h"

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
  if (!args.sequence && (args.pose_noise_mm > 0 || args.pose_noise_deg > 0 || args.no_poses)) {
    throw ConfigError("--pose-noise-mm, --pose-noise-deg and --no-poses need --sequence");
  }
  if (args.clutter && (args.sequence || args.workpieces || !args.models.empty())) {
    throw ConfigError("--clutter does not combine with --sequence, --workpieces or --model");
  }
  if (args.sequence) {
    synth::SequenceOptions sequence_options;
    sequence_options.width = args.width;
    sequence_options.height = args.height;
    sequence_options.frames = args.frames;
    sequence_options.initial_objects = args.min_objects;
    sequence_options.max_objects = args.max_objects;
    sequence_options.event_every = args.event_every;
    sequence_options.look_alike_share = args.look_alike_share;
    sequence_options.include_flat = !args.no_flat;
    sequence_options.pose_noise_mm = args.pose_noise_mm;
    sequence_options.pose_noise_deg = args.pose_noise_deg;
    sequence_options.poses = !args.no_poses;
    const synth::Sequence sequence = synth::RandomSequence(args.seed, sequence_options);
    for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
      const auto frame = synth::Render(sequence.frames[i]);
      // Stamped stems, 100 ms apart: the frames are a timed sequence.
      char stem[48];
      std::snprintf(stem, sizeof stem, "frame_%019lld", 1765700000000000000LL + static_cast<long long>(i) * 100000000LL);
      synth::WriteFrame(args.out, stem, frame, sequence.reported_poses[i]);
      objects += frame.objects.size();
    }
    std::ofstream(fs::path(args.out) / "sequence.json") << synth::SequenceJson(sequence);
    std::printf("wrote a sequence of %d frames (%zu events, %zu object views) to %s: pcd/, rgbd/, labels/, truth/, "
                "semantic_maps/, sequence.json\n",
                args.frames, sequence.events.size(), objects, args.out.c_str());
    return kExitOk;
  }
  std::vector<synth::CatalogueModel> catalogue;
  if (args.workpieces) catalogue = synth::Workpieces();
  for (const std::string& item : args.models) {
    const auto eq = item.find('=');
    const std::string file = eq == std::string::npos ? item : item.substr(eq + 1);
    const std::string name = eq == std::string::npos ? fs::path(file).stem().string() : item.substr(0, eq);
    if (name.empty()) throw ConfigError("--model " + item + ": empty model name");
    catalogue.push_back(synth::Canonical(name, ReadObj(file)));
  }
  if (!catalogue.empty()) {
    if (args.sequence) throw ConfigError("--sequence does not place model objects (--workpieces, --model)");
    // The meshes in the frame the truth poses refer to, for `percas model add`.
    fs::create_directories(fs::path(args.out) / "models");
    for (const auto& m : catalogue) WriteObj((fs::path(args.out) / "models" / (m.name + ".obj")).string(), *m.mesh);
    synth::ModelSceneOptions model_options;
    model_options.width = args.width;
    model_options.height = args.height;
    model_options.max_models = args.max_models;
    std::size_t models = 0;
    for (int i = 0; i < args.frames; ++i) {
      const auto frame = synth::Render(synth::RandomModelScene(args.seed + static_cast<std::uint64_t>(i), catalogue, model_options));
      char stem[32];
      std::snprintf(stem, sizeof stem, "scene_%05d", i);
      synth::WriteFrame(args.out, stem, frame);
      models += frame.models.size();
    }
    std::printf("wrote %d frames (%zu model objects) to %s: pcd/, rgbd/, labels/, truth/ (\"models\": poses), "
                "semantic_maps/, models/ (meshes in the truth poses' model frame)\n",
                args.frames, models, args.out.c_str());
    return kExitOk;
  }
  synth::ClutterSceneOptions clutter_options;
  clutter_options.width = args.width;
  clutter_options.height = args.height;
  clutter_options.printed_share = args.printed;
  for (int i = 0; i < args.frames; ++i) {
    const auto seed = args.seed + static_cast<std::uint64_t>(i);
    const auto frame =
        synth::Render(args.clutter ? synth::RandomClutterScene(seed, clutter_options) : synth::RandomScene(seed, options));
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
