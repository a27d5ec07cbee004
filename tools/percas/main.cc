// percas: run, validate and describe perception pipelines.
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.h"
#include "percas/error.h"
#include "percas/frame_memory.h"
#include "percas/version.h"

namespace {

using namespace percas::cli;

void AddVersion(CLI::App& app) {
  app.set_version_flag("--version", std::string("percas ") + percas::LibraryVersion() + " (ABI " +
                                        std::to_string(percas::LibraryAbiVersion()) + ")");
}

// What the command line says: every command's arguments and its parser.
struct CommandLine {
  std::vector<std::string> plugin_path;
  RunArguments run;
  MemoryArguments memory;
  std::vector<std::string> validate_files;
  bool list_annotators = false, list_types = false, markdown = false;
  std::string annotator;
  SynthArguments synth;
  ModelArguments model;
  ColorModelArguments colormodel;
  QueryArguments query;
  WorkerArguments worker;
  JobsArguments jobs;
  CLI::App* worker_cmd = nullptr;
  CLI::App *render_cmd = nullptr, *report_cmd = nullptr, *serve_cmd = nullptr;
  ServeArguments serve;
  RenderArguments render;
  ReportArguments report;
  std::vector<CLI::App*> jobs_cmds;
  CLI::App* query_cmd = nullptr;
  CLI::App* plan_cmd = nullptr;
  CLI::App *run_cmd = nullptr, *memory_cmd = nullptr, *stats_cmd = nullptr, *ls_cmd = nullptr, *show_cmd = nullptr,
           *export_cmd = nullptr, *import_cmd = nullptr, *validate_cmd = nullptr, *describe_cmd = nullptr,
           *synth_cmd = nullptr, *model_cmd = nullptr, *model_add = nullptr, *model_ls = nullptr,
           *colormodel_cmd = nullptr, *colormodel_learn = nullptr;
};

void AddRun(CLI::App& app, CommandLine& c) {
  c.run_cmd = app.add_subcommand("run", "Run a pipeline over frames, one JSON line per frame");
  AddVersion(*c.run_cmd);
  c.run_cmd->add_option("pipeline", c.run.pipeline,
                        "pipeline descriptor (YAML file), or the name of a shipped one (tabletop); "
                        "with --query, default: the planned one");
  c.run_cmd->add_option("--query", c.run.query,
                        "answer this query (JSON or @FILE) from what the run perceives: one JSON document on "
                        "stdout; the frames' JSON lines go to --output only");
  c.run_cmd->add_option("-i,--input", c.run.inputs,
                      "PCD files or directories (pcd source), or one rgbd directory; "
                      "default: the descriptor's source.path");
  c.run_cmd->add_option("-o,--output", c.run.output, "write JSON lines here instead of stdout");
  c.run_cmd->add_option("--masks", c.run.masks,
                      "write a 16-bit PNG per frame: 0 no object, k the k-th object");
  c.run_cmd->add_flag("--masks-preview", c.run.masks_preview,
                      "with --masks: also <stem>.preview.png, the mask in colours an image viewer shows");
  c.run_cmd->add_option("--overlay", c.run.overlay,
                        "write <stem>.png per frame here: the frame's picture with each object tinted in its "
                        "identity's colour, boxed and labelled, and the support plane outlined");
  c.run_cmd->add_option("--overlay-format", c.run.overlay_format,
                        "png, or jpg: about a millisecond to encode a VGA frame instead of seven")
      ->check(CLI::IsMember({"png", "jpg"}))
      ->capture_default_str();
  c.run_cmd->add_option("-n,--limit", c.run.limit, "stop after N frames");
  c.run_cmd->add_option("--set", c.run.overrides, "override a parameter: STEP.PARAM=VALUE");
  c.run_cmd->add_option("--profile", c.run.profile,
                        "write each annotator's mean time per frame (from the second frame on) to this JSON file, "
                        "for percas plan --costs");
  c.run_cmd->add_option("--memory", c.run.memory,
                      "store every analysed frame in this perceptual memory (sqlite:PATH or a file path)");
  c.run_cmd->add_option("--memory-spill", c.run.memory_spill,
                      "with a MongoDB memory: embedded store for scenes queued while the server is "
                      "unreachable (default: percas-spill.db)");
  c.run_cmd
      ->add_option("--memory-store", c.run.memory_store,
                   "derived views stored besides the sensor's (default: none; rebuilt on replay)")
      ->delimiter(',')
      ->check(CLI::IsMember({"normals", "labels"}));
  c.run_cmd->add_option("--from", c.run.from,
                      "replay (--input sqlite:PATH): first stored time, ISO 8601 UTC "
                      "(2026-12-13T23:12:19Z) or ns since the epoch");
  c.run_cmd->add_option("--to", c.run.to, "replay: last stored time, as --from");
  c.run_cmd->add_flag("-q,--quiet", c.run.quiet, "no progress output");
}

void AddPictures(CLI::App& app, CommandLine& c) {
  c.render_cmd = app.add_subcommand("render", "Draw a finished run's objects over its frames: RESULTS.jsonl --input FRAMES --out DIR");
  c.render_cmd->add_option("results", c.render.results, "the JSON lines of percas run")->required()->check(CLI::ExistingFile);
  c.render_cmd->add_option("-i,--input", c.render.inputs, "the frames the run read (PCD files or directories, or an rgbd directory)")
      ->required();
  c.render_cmd->add_option("--out", c.render.out, "directory for one <stem>.png per frame")->required();
  c.render_cmd->add_option("--masks", c.render.masks, "the run's --masks directory: objects are tinted (else boxes and labels only)");
  c.render_cmd->add_flag("-q,--quiet", c.render.quiet, "no summary on stderr");

  c.serve_cmd = app.add_subcommand("serve", "A read-only web browser of a memory's scenes and objects: MEMORY [--port 8080]");
  c.serve_cmd->add_option("memory", c.serve.memory, "memory URI (sqlite:PATH, a PATH, or mongodb://...)")->required();
  c.serve_cmd->add_option("--port", c.serve.port, "TCP port; 0: any free one (printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  c.serve_cmd->add_option("--bind", c.serve.bind, "address to listen on; anything but loopback exposes the memory")
      ->capture_default_str();
  c.serve_cmd->add_option("--map", c.serve.map, "semantic map YAML, for queries with \"inside\"")->check(CLI::ExistingFile);
  c.serve_cmd->add_option("--threads", c.serve.threads, "requests handled at once")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();

  c.report_cmd = app.add_subcommand("report", "One self-contained HTML page about a run: RESULTS.jsonl -o report.html");
  c.report_cmd->add_option("results", c.report.results, "the JSON lines of percas run")->required()->check(CLI::ExistingFile);
  c.report_cmd->add_option("-o,--output", c.report.output, "the HTML file to write")->capture_default_str();
  c.report_cmd->add_option("--overlays", c.report.overlays, "directory of <stem>.png overlays (--overlay, percas render): thumbnails");
  c.report_cmd->add_option("--title", c.report.title, "heading (default: the results file's name)");
}

void AddMemory(CLI::App& app, CommandLine& c) {
  c.memory_cmd = app.add_subcommand("memory", "Inspect, export and import a perceptual memory");
  c.memory_cmd->require_subcommand(1);
  c.stats_cmd = c.memory_cmd->add_subcommand("stats", "Scenes, objects, size and time range");
  c.stats_cmd->add_option("memory", c.memory.uri, "sqlite:PATH or a file path")->required();
  c.ls_cmd = c.memory_cmd->add_subcommand("ls", "List stored scenes (or remembered objects)");
  c.ls_cmd->add_option("memory", c.memory.uri, "sqlite:PATH or a file path")->required();
  c.ls_cmd->add_flag("--objects", c.memory.objects, "list the remembered objects with their state");
  c.show_cmd = c.memory_cmd->add_subcommand("show", "Print one scene (or object) document as extended JSON");
  c.show_cmd->add_option("memory", c.memory.uri, "sqlite:PATH or a file path")->required();
  c.show_cmd->add_option("id", c.memory.id, "scene id (24 hex digits) or object identity")->required();
  c.export_cmd = c.memory_cmd->add_subcommand("export", "Write <collection>.bson files (mongodump layout)");
  c.export_cmd->add_option("memory", c.memory.uri, "sqlite:PATH or a file path")->required();
  c.export_cmd->add_option("directory", c.memory.directory, "output directory")->required();
  c.export_cmd->add_option("--format", c.memory.format, "bson (concatenated documents, as mongodump writes)")
      ->check(CLI::IsMember({"bson"}));
  c.import_cmd = c.memory_cmd->add_subcommand("import", "Read <collection>.bson files into a memory");
  c.import_cmd->add_option("memory", c.memory.uri, "sqlite:PATH or a file path")->required();
  c.import_cmd->add_option("directory", c.memory.directory, "directory with scenes.bson / objects.bson")->required();
}

void AddQuery(CLI::App& app, CommandLine& c) {
  c.query_cmd = app.add_subcommand("query", "Answer a query from a perceptual memory, one JSON document: MEMORY QUERY");
  c.query_cmd->add_option("memory", c.query.memory, "memory URI (sqlite:PATH, a PATH, or mongodb://...)")->required();
  c.query_cmd->add_option("query", c.query.query,
                          "JSON, e.g. '{\"detect\": {\"color\": \"red\", \"shape\": \"cylinder\"}}', a Prolog "
                          "goal, e.g. 'detect([color:red, shape:cylinder], Objects)', or @FILE")
      ->required();
  c.query_cmd->add_option("--rules", c.query.rules, "Prolog rule file(s) a Prolog goal may use");
  c.query_cmd->add_option("--set", c.query.overrides,
                          "examine: a parameter of a planned step, STEP.PARAM=VALUE (steps are named after their "
                          "annotators, e.g. PsorrAnnotator.library=models.psorr)");
  c.query_cmd->add_option("--map", c.query.map,
                          "semantic map YAML: its regions for \"inside\" (and Prolog inside/2), its expected "
                          "objects for {\"expect\": {}}");
  c.query_cmd->add_option("-p,--pipeline", c.query.pipeline,
                          "examine with \"queue\": the asynchronous pipeline whose workers (percas worker -p) run it");
  c.plan_cmd = app.add_subcommand("plan", "Print the pipeline a query needs on live frames, as a descriptor: QUERY");
  c.plan_cmd->add_option("query", c.query.query, "JSON query, or @FILE")->required();
  c.plan_cmd->add_option("--costs", c.query.costs,
                         "measured step times (percas run --profile): where several annotators can provide an "
                         "output, the plan takes the cheapest");
  c.plan_cmd->add_option("--source", c.query.source, "what the frames come as")
      ->check(CLI::IsMember({"pcd", "rgbd"}))
      ->capture_default_str();
}

void AddWorker(CLI::App& app, CommandLine& c) {
  c.worker_cmd = app.add_subcommand(
      "worker", "Run the asynchronous steps of a pipeline on the jobs its runs queued in a memory: MEMORY --pipeline FILE");
  c.worker_cmd->add_option("memory", c.worker.memory, "memory URI (sqlite:PATH or a PATH)")->required();
  c.worker_cmd->add_option("-p,--pipeline", c.worker.pipeline, "the descriptor whose async steps the jobs name")
      ->required();
  c.worker_cmd->add_option("--set", c.worker.overrides, "override a parameter: STEP.PARAM=VALUE");
  c.worker_cmd->add_option("--name", c.worker.name, "the lease owner's name (default: host:pid)");
  c.worker_cmd->add_option("-j,--concurrency", c.worker.concurrency, "jobs run at once")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  c.worker_cmd->add_option("--lease", c.worker.lease_s, "seconds a claimed job is held without renewal")
      ->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  c.worker_cmd->add_option("--max-failures", c.worker.max_failures, "failures before a job is quarantined")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  c.worker_cmd->add_option("--poll-ms", c.worker.poll_ms, "how often an idle worker looks for jobs (at most this long on a MongoDB change stream)")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  c.worker_cmd->add_flag("--until-idle", c.worker.until_idle, "exit once no job of the pipeline is queued or leased");
  c.worker_cmd->add_flag("-q,--quiet", c.worker.quiet, "no messages on stderr");
  auto* jobs = app.add_subcommand("jobs", "The job queue of a memory: stats, ls, retry, purge");
  jobs->require_subcommand(1);
  for (const auto& [name, doc] : std::vector<std::pair<std::string, std::string>>{
           {"stats", "counts by state, wait and run time percentiles, jobs done per worker (JSON)"},
           {"ls", "every job, one JSON line each"},
           {"retry", "queue quarantined jobs again"},
           {"purge", "remove done jobs (their results stay)"}}) {
    auto* sub = jobs->add_subcommand(name, doc);
    sub->add_option("memory", c.jobs.memory, "memory URI")->required();
    if (name == "ls") sub->add_option("--state", c.jobs.state, "queued, leased, done or quarantined");
    c.jobs_cmds.push_back(sub);
  }
}

void AddValidateAndDescribe(CLI::App& app, CommandLine& c) {
  c.validate_cmd = app.add_subcommand("validate", "Check pipeline descriptors without running them");
  AddVersion(*c.validate_cmd);
  c.validate_cmd->add_option("pipeline", c.validate_files, "pipeline descriptors")->required();

  c.describe_cmd = app.add_subcommand("describe", "Print annotators, their parameters and contracts, or the type catalogue");
  AddVersion(*c.describe_cmd);
  auto* annotators_flag = c.describe_cmd->add_flag("--annotators", c.list_annotators, "list registered annotators");
  auto* types_flag = c.describe_cmd->add_flag("--types", c.list_types, "print the feature-structure type catalogue");
  auto* markdown_flag = c.describe_cmd->add_flag(
      "--markdown", c.markdown, "every annotator's contract and parameters as Markdown (docs/annotator-reference.md)");
  markdown_flag->excludes(types_flag)->excludes(annotators_flag);
  auto* name_option = c.describe_cmd->add_option("annotator", c.annotator, "one annotator to describe in full");
  annotators_flag->excludes(types_flag)->excludes(name_option);
  types_flag->excludes(name_option);
}

void AddSynth(CLI::App& app, CommandLine& c) {
  c.synth_cmd = app.add_subcommand("synth", "Render synthetic RGB-D tabletop scenes with ground truth");
  AddVersion(*c.synth_cmd);
  c.synth_cmd->add_option("-o,--out", c.synth.out, "output directory")->capture_default_str();
  c.synth_cmd->add_option("-n,--frames", c.synth.frames, "number of frames")->check(CLI::Range(1, 100000))->capture_default_str();
  c.synth_cmd->add_option("--seed", c.synth.seed, "first scene's seed; frame i uses seed + i")->capture_default_str();
  c.synth_cmd->add_option("--width", c.synth.width, "image width")->check(CLI::Range(16, 4096))->capture_default_str();
  c.synth_cmd->add_option("--height", c.synth.height, "image height")->check(CLI::Range(16, 4096))->capture_default_str();
  c.synth_cmd->add_option("--min-objects", c.synth.min_objects, "objects per scene, at least")->check(CLI::Range(0, 30))->capture_default_str();
  c.synth_cmd->add_option("--max-objects", c.synth.max_objects, "objects per scene, at most")->check(CLI::Range(0, 30))->capture_default_str();
  c.synth_cmd->add_flag("--no-flat", c.synth.no_flat, "no flat objects (cutlery, paper)");
  c.synth_cmd->add_flag("--sequence", c.synth.sequence,
                      "one table seen by an orbiting camera while objects are added, moved (also while their place is out of "
                      "view), taken away and put back, with look-alike pairs; "
                      "--min-objects at the start, --max-objects distinct ones in all; truth ids are identities");
  c.synth_cmd->add_option("--event-every", c.synth.event_every, "with --sequence: frames between changes (0: none)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  c.synth_cmd->add_option("--look-alikes", c.synth.look_alike_share,
                          "with --sequence: share of added objects that copy the shape, colour and size of one in view")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();

  c.synth_cmd->add_option("--pose-noise-mm", c.synth.pose_noise_mm,
                          "with --sequence: Gaussian noise (per axis, mm) on the camera poses written to poses.txt, "
                          "as a robot's localisation gives; the frames are rendered from the true poses")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  c.synth_cmd->add_option("--pose-noise-deg", c.synth.pose_noise_deg,
                          "with --sequence: Gaussian noise (per axis, degrees) on the camera orientations written to poses.txt")
      ->check(CLI::Range(0.0, 90.0))
      ->capture_default_str();
  c.synth_cmd->add_flag("--no-poses", c.synth.no_poses, "with --sequence: write no poses.txt (percas must do without camera poses)");

  c.synth_cmd->add_flag("--clutter", c.synth.clutter,
                      "touching (0-2 mm apart) and stacked pairs of objects of different colours, 1-3 pairs per scene");
  c.synth_cmd->add_option("--printed", c.synth.printed,
                        "with --clutter: share of pairs where one object carries a printed band of a third colour")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  c.synth_cmd->add_flag("--workpieces", c.synth.workpieces,
                      "place model objects: the built-in workpieces l_bracket, flanged_shaft and boss_block");
  c.synth_cmd->add_option("--model", c.synth.models,
                        "place model objects: a mesh ([NAME=]FILE.obj; NAME defaults to the file's stem); repeatable")
      ->type_name("[NAME=]FILE");
  c.synth_cmd->add_option("--max-models", c.synth.max_models, "with model objects: 1 to this many per scene, among 1-4 distractors")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();
}

void AddModels(CLI::App& app, CommandLine& c) {
  c.model_cmd = app.add_subcommand("model", "PSORR model libraries: add models from meshes or clouds, list them");
  c.model_cmd->require_subcommand(1);
  c.model_add = c.model_cmd->add_subcommand("add", "add (or replace) a model: LIBRARY NAME FILE (.obj or .pcd)");
  c.model_add->add_option("library", c.model.library, "model library file (created when absent)")->required();
  c.model_add->add_option("name", c.model.name, "model name")->required();
  c.model_add->add_option("file", c.model.file, "mesh (.obj) or point cloud (.pcd), metres")->required()->check(CLI::ExistingFile);
  c.model_add->add_option("--spacing", c.model.spacing, "surface sampling distance, metres")
      ->check(CLI::Range(0.0005, 0.1))
      ->capture_default_str();
  c.model_ls = c.model_cmd->add_subcommand("ls", "list the models of a library: LIBRARY");
  c.model_ls->add_option("library", c.model.library, "model library file")->required()->check(CLI::ExistingFile);

  c.colormodel_cmd = app.add_subcommand("colormodel", "Colour models of GraphCutColorSegmentation");
  c.colormodel_cmd->require_subcommand(1);
  c.colormodel_learn = c.colormodel_cmd->add_subcommand(
      "learn", "fit label Gaussians from labelled pixels: FRAMES... --masks DIR --labels labels.yaml -o model.yaml");
  c.colormodel_learn->add_option("frames", c.colormodel.frames, "coloured .pcd clouds or colour images")
      ->required()
      ->check(CLI::ExistingFile);
  c.colormodel_learn->add_option("--masks", c.colormodel.masks,
                               "directory of 16-bit <stem>.png masks (without it, a PCD's label field is used)");
  c.colormodel_learn->add_option("--labels", c.colormodel.labels, "YAML mapping mask values to label names ('101: red')")
      ->required()
      ->check(CLI::ExistingFile);
  c.colormodel_learn->add_option("-o,--output", c.colormodel.output, "colour model YAML to write")->required();
  c.colormodel_learn->add_option("--base", c.colormodel.base,
                               "default: learned labels replace or extend the built-in ones; none: only learned labels")
      ->check(CLI::IsMember({"default", "none"}))
      ->capture_default_str();
  c.colormodel_learn->add_option("--min-samples", c.colormodel.min_samples, "fewest pixels a label is learned from")
      ->check(CLI::Range(3, 100000000))
      ->capture_default_str();
}

// Commands that need no plugins; -1 when the command line names another.
int RunWithoutPlugins(CommandLine& c) {
  try {
    if (*c.model_cmd) {
      c.model.action = *c.model_add ? "add" : "ls";
      return Model(c.model);
    }
    if (*c.colormodel_cmd) return ColorModelLearn(c.colormodel);
    if (*c.synth_cmd) return Synth(c.synth);
    if (*c.report_cmd) return Report(c.report);
  } catch (const std::exception& e) {
    std::cerr << "percas: " << e.what() << "\n";
    return kExitFailure;
  }
  return -1;
}

int RunWithPlugins(CommandLine& c) {
  // A broken plugin file is a warning: it only fails a pipeline that needs
  // what it would have registered (and the unknown-annotator error says why).
  percas::Registry registry;
  auto dirs = percas::Registry::DefaultPluginDirs();
  dirs.insert(dirs.begin(), c.plugin_path.begin(), c.plugin_path.end());
  registry.LoadPlugins(dirs, percas::Registry::OnBrokenPlugin::kSkip);
  for (const auto& failure : registry.plugin_failures()) std::cerr << "percas: warning: " << failure << "\n";
  for (const auto& warning : registry.plugin_warnings()) std::cerr << "percas: warning: " << warning << "\n";
  try {
    if (*c.run_cmd && !c.run.query.empty()) return RunForQuery(registry, c.run);
    if (*c.run_cmd && c.run.pipeline.empty()) {
      std::cerr << "percas: run: a pipeline descriptor is needed (or --query to plan one)\n";
      return kExitInvalid;
    }
    if (*c.run_cmd) return Run(registry, c.run);
    if (*c.query_cmd) return QueryMemory(registry, c.query);
    if (*c.plan_cmd) return PlanForQuery(registry, c.query);
    if (*c.worker_cmd) return Worker(registry, c.worker);
    if (*c.render_cmd) return Render(registry, c.render);
    if (*c.serve_cmd) return Serve(registry, c.serve);
    for (auto* sub : c.jobs_cmds) {
      if (*sub) {
        c.jobs.action = sub->get_name();
        return Jobs(c.jobs);
      }
    }
    for (auto* sub : {c.stats_cmd, c.ls_cmd, c.show_cmd, c.export_cmd, c.import_cmd}) {
      if (*sub) {
        c.memory.action = sub->get_name();
        return Memory(registry, c.memory);
      }
    }
    if (*c.validate_cmd) return Validate(registry, c.validate_files);
    if (c.list_types) return DescribeTypes(registry);
    if (c.markdown) return DescribeAnnotatorsMarkdown(registry);
    if (!c.annotator.empty()) return DescribeAnnotator(registry, c.annotator);
    return DescribeAnnotators(registry);
  } catch (const percas::ConfigError& e) {
    std::cerr << "percas: " << e.what() << "\n";
    return kExitInvalid;
  } catch (const std::exception& e) {
    std::cerr << "percas: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace

int main(int argc, char** argv) {
  percas::RetainFreedFrameMemory();
  CLI::App app{"percas: robot perception pipelines over RGB-D frames"};
  AddVersion(app);
  app.require_subcommand(1);
  CommandLine c;
  app.add_option("--plugin-path", c.plugin_path,
                 "also load plugins from this directory (searched before PERCAS_PLUGIN_PATH; repeatable)");
  app.fallthrough();  // `percas run P --plugin-path DIR` as well as `percas --plugin-path DIR run P`
  AddRun(app, c);
  AddMemory(app, c);
  AddQuery(app, c);
  AddWorker(app, c);
  AddPictures(app, c);
  AddValidateAndDescribe(app, c);
  AddSynth(app, c);
  AddModels(app, c);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitInvalid;
  }
  if (const int rc = RunWithoutPlugins(c); rc >= 0) return rc;
  return RunWithPlugins(c);
}
