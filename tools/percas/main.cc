// percas: run, validate and describe perception pipelines.
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.h"
#include "percas/error.h"
#include "percas/frame_memory.h"
#include "percas/version.h"

namespace {

void AddVersion(CLI::App& app) {
  app.set_version_flag("--version", std::string("percas ") + percas::LibraryVersion() + " (ABI " +
                                        std::to_string(percas::LibraryAbiVersion()) + ")");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace percas::cli;
  percas::RetainFreedFrameMemory();
  CLI::App app{"percas: robot perception pipelines over RGB-D frames"};
  AddVersion(app);
  app.require_subcommand(1);
  std::vector<std::string> plugin_path;
  app.add_option("--plugin-path", plugin_path,
                 "also load plugins from this directory (searched before PERCAS_PLUGIN_PATH; repeatable)");
  app.fallthrough();  // `percas run P --plugin-path DIR` as well as `percas --plugin-path DIR run P`

  RunArguments run;
  auto* run_cmd = app.add_subcommand("run", "Run a pipeline over frames, one JSON line per frame");
  AddVersion(*run_cmd);
  run_cmd->add_option("pipeline", run.pipeline, "pipeline descriptor (YAML)")->required();
  run_cmd->add_option("-i,--input", run.inputs,
                      "PCD files or directories (pcd source), or one rgbd directory; "
                      "default: the descriptor's source.path");
  run_cmd->add_option("-o,--output", run.output, "write JSON lines here instead of stdout");
  run_cmd->add_option("--masks", run.masks,
                      "write a 16-bit PNG per frame: 0 no object, k the k-th object");
  run_cmd->add_option("-n,--limit", run.limit, "stop after N frames");
  run_cmd->add_option("--set", run.overrides, "override a parameter: STEP.PARAM=VALUE");
  run_cmd->add_option("--memory", run.memory,
                      "store every analysed frame in this perceptual memory (sqlite:PATH or a file path)");
  run_cmd->add_option("--memory-spill", run.memory_spill,
                      "with a MongoDB memory: embedded store for scenes queued while the server is "
                      "unreachable (default: percas-spill.db)");
  run_cmd
      ->add_option("--memory-store", run.memory_store,
                   "derived views stored besides the sensor's (default: none; rebuilt on replay)")
      ->delimiter(',')
      ->check(CLI::IsMember({"normals", "labels"}));
  run_cmd->add_option("--from", run.from,
                      "replay (--input sqlite:PATH): first stored time, ISO 8601 UTC "
                      "(2026-12-13T23:12:19Z) or ns since the epoch");
  run_cmd->add_option("--to", run.to, "replay: last stored time, as --from");
  run_cmd->add_flag("-q,--quiet", run.quiet, "no progress output");

  MemoryArguments memory;
  auto* memory_cmd = app.add_subcommand("memory", "Inspect, export and import a perceptual memory");
  memory_cmd->require_subcommand(1);
  auto* stats_cmd = memory_cmd->add_subcommand("stats", "Scenes, objects, size and time range");
  stats_cmd->add_option("memory", memory.uri, "sqlite:PATH or a file path")->required();
  auto* ls_cmd = memory_cmd->add_subcommand("ls", "List stored scenes (or remembered objects)");
  ls_cmd->add_option("memory", memory.uri, "sqlite:PATH or a file path")->required();
  ls_cmd->add_flag("--objects", memory.objects, "list the remembered objects with their state");
  auto* show_cmd = memory_cmd->add_subcommand("show", "Print one scene (or object) document as extended JSON");
  show_cmd->add_option("memory", memory.uri, "sqlite:PATH or a file path")->required();
  show_cmd->add_option("id", memory.id, "scene id (24 hex digits) or object identity")->required();
  auto* export_cmd = memory_cmd->add_subcommand("export", "Write <collection>.bson files (mongodump layout)");
  export_cmd->add_option("memory", memory.uri, "sqlite:PATH or a file path")->required();
  export_cmd->add_option("directory", memory.directory, "output directory")->required();
  export_cmd->add_option("--format", memory.format, "bson (concatenated documents, as mongodump writes)")
      ->check(CLI::IsMember({"bson"}));
  auto* import_cmd = memory_cmd->add_subcommand("import", "Read <collection>.bson files into a memory");
  import_cmd->add_option("memory", memory.uri, "sqlite:PATH or a file path")->required();
  import_cmd->add_option("directory", memory.directory, "directory with scenes.bson / objects.bson")->required();

  std::vector<std::string> validate_files;
  auto* validate_cmd = app.add_subcommand("validate", "Check pipeline descriptors without running them");
  AddVersion(*validate_cmd);
  validate_cmd->add_option("pipeline", validate_files, "pipeline descriptors")->required();

  bool list_annotators = false;
  bool list_types = false;
  std::string annotator;
  auto* describe_cmd = app.add_subcommand("describe", "Print annotators, their parameters and contracts, or the type catalogue");
  AddVersion(*describe_cmd);
  auto* annotators_flag = describe_cmd->add_flag("--annotators", list_annotators, "list registered annotators");
  auto* types_flag = describe_cmd->add_flag("--types", list_types, "print the feature-structure type catalogue");
  bool markdown = false;
  auto* markdown_flag = describe_cmd->add_flag(
      "--markdown", markdown, "every annotator's contract and parameters as Markdown (docs/annotator-reference.md)");
  markdown_flag->excludes(types_flag)->excludes(annotators_flag);
  auto* name_option = describe_cmd->add_option("annotator", annotator, "one annotator to describe in full");
  annotators_flag->excludes(types_flag)->excludes(name_option);
  types_flag->excludes(name_option);

  SynthArguments synth;
  auto* synth_cmd = app.add_subcommand("synth", "Render synthetic RGB-D tabletop scenes with ground truth");
  AddVersion(*synth_cmd);
  synth_cmd->add_option("-o,--out", synth.out, "output directory")->capture_default_str();
  synth_cmd->add_option("-n,--frames", synth.frames, "number of frames")->check(CLI::Range(1, 100000))->capture_default_str();
  synth_cmd->add_option("--seed", synth.seed, "first scene's seed; frame i uses seed + i")->capture_default_str();
  synth_cmd->add_option("--width", synth.width, "image width")->check(CLI::Range(16, 4096))->capture_default_str();
  synth_cmd->add_option("--height", synth.height, "image height")->check(CLI::Range(16, 4096))->capture_default_str();
  synth_cmd->add_option("--min-objects", synth.min_objects, "objects per scene, at least")->check(CLI::Range(0, 30))->capture_default_str();
  synth_cmd->add_option("--max-objects", synth.max_objects, "objects per scene, at most")->check(CLI::Range(0, 30))->capture_default_str();
  synth_cmd->add_flag("--no-flat", synth.no_flat, "no flat objects (cutlery, paper)");
  synth_cmd->add_flag("--sequence", synth.sequence,
                      "one table seen by an orbiting camera while objects are added, moved and taken away; "
                      "--min-objects at the start, --max-objects distinct ones in all; truth ids are identities");
  synth_cmd->add_option("--event-every", synth.event_every, "with --sequence: frames between changes (0: none)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();

  synth_cmd->add_flag("--clutter", synth.clutter,
                      "touching (0-2 mm apart) and stacked pairs of objects of different colours, 1-3 pairs per scene");
  synth_cmd->add_option("--printed", synth.printed,
                        "with --clutter: share of pairs where one object carries a printed band of a third colour")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  synth_cmd->add_flag("--workpieces", synth.workpieces,
                      "place model objects: the built-in workpieces l_bracket, flanged_shaft and boss_block");
  synth_cmd->add_option("--model", synth.models,
                        "place model objects: a mesh ([NAME=]FILE.obj; NAME defaults to the file's stem); repeatable")
      ->type_name("[NAME=]FILE");
  synth_cmd->add_option("--max-models", synth.max_models, "with model objects: 1 to this many per scene, among 1-4 distractors")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();

  ModelArguments model;
  auto* model_cmd = app.add_subcommand("model", "PSORR model libraries: add models from meshes or clouds, list them");
  model_cmd->require_subcommand(1);
  auto* model_add = model_cmd->add_subcommand("add", "add (or replace) a model: LIBRARY NAME FILE (.obj or .pcd)");
  model_add->add_option("library", model.library, "model library file (created when absent)")->required();
  model_add->add_option("name", model.name, "model name")->required();
  model_add->add_option("file", model.file, "mesh (.obj) or point cloud (.pcd), metres")->required()->check(CLI::ExistingFile);
  model_add->add_option("--spacing", model.spacing, "surface sampling distance, metres")
      ->check(CLI::Range(0.0005, 0.1))
      ->capture_default_str();
  auto* model_ls = model_cmd->add_subcommand("ls", "list the models of a library: LIBRARY");
  model_ls->add_option("library", model.library, "model library file")->required()->check(CLI::ExistingFile);

  ColorModelArguments colormodel;
  auto* colormodel_cmd = app.add_subcommand("colormodel", "Colour models of GraphCutColorSegmentation");
  colormodel_cmd->require_subcommand(1);
  auto* colormodel_learn = colormodel_cmd->add_subcommand(
      "learn", "fit label Gaussians from labelled pixels: FRAMES... --masks DIR --labels labels.yaml -o model.yaml");
  colormodel_learn->add_option("frames", colormodel.frames, "coloured .pcd clouds or colour images")
      ->required()
      ->check(CLI::ExistingFile);
  colormodel_learn->add_option("--masks", colormodel.masks,
                               "directory of 16-bit <stem>.png masks (without it, a PCD's label field is used)");
  colormodel_learn->add_option("--labels", colormodel.labels, "YAML mapping mask values to label names ('101: red')")
      ->required()
      ->check(CLI::ExistingFile);
  colormodel_learn->add_option("-o,--output", colormodel.output, "colour model YAML to write")->required();
  colormodel_learn->add_option("--base", colormodel.base,
                               "default: learned labels replace or extend the built-in ones; none: only learned labels")
      ->check(CLI::IsMember({"default", "none"}))
      ->capture_default_str();
  colormodel_learn->add_option("--min-samples", colormodel.min_samples, "fewest pixels a label is learned from")
      ->check(CLI::Range(3, 100000000))
      ->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitInvalid;
  }

  if (*model_cmd) {
    try {
      model.action = *model_add ? "add" : "ls";
      return Model(model);
    } catch (const std::exception& e) {
      std::cerr << "percas: " << e.what() << "\n";
      return kExitFailure;
    }
  }
  if (*colormodel_cmd) {
    try {
      return ColorModelLearn(colormodel);
    } catch (const std::exception& e) {
      std::cerr << "percas: " << e.what() << "\n";
      return kExitFailure;
    }
  }
  if (*synth_cmd) {
    try {
      return Synth(synth);
    } catch (const std::exception& e) {
      std::cerr << "percas: " << e.what() << "\n";
      return kExitFailure;
    }
  }

  // A broken plugin file is a warning: it only fails a pipeline that needs
  // what it would have registered (and the unknown-annotator error says why).
  percas::Registry registry;
  auto dirs = percas::Registry::DefaultPluginDirs();
  dirs.insert(dirs.begin(), plugin_path.begin(), plugin_path.end());
  registry.LoadPlugins(dirs, percas::Registry::OnBrokenPlugin::kSkip);
  for (const auto& failure : registry.plugin_failures()) std::cerr << "percas: warning: " << failure << "\n";
  for (const auto& warning : registry.plugin_warnings()) std::cerr << "percas: warning: " << warning << "\n";

  try {
    if (*run_cmd) return Run(registry, run);
    for (auto* sub : {stats_cmd, ls_cmd, show_cmd, export_cmd, import_cmd}) {
      if (*sub) {
        memory.action = sub->get_name();
        return Memory(registry, memory);
      }
    }
    if (*validate_cmd) return Validate(registry, validate_files);
    if (list_types) return DescribeTypes(registry);
    if (markdown) return DescribeAnnotatorsMarkdown(registry);
    if (!annotator.empty()) return DescribeAnnotator(registry, annotator);
    return DescribeAnnotators(registry);
  } catch (const percas::ConfigError& e) {
    std::cerr << "percas: " << e.what() << "\n";
    return kExitInvalid;
  } catch (const std::exception& e) {
    std::cerr << "percas: " << e.what() << "\n";
    return kExitFailure;
  }
}
