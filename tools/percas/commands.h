#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "percas/registry.h"

namespace percas::cli {

// Exit codes of every command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the run failed (unreadable input, a step stopped it)
inline constexpr int kExitInvalid = 2;  // invalid descriptor, arguments or plugins

struct RunArguments {
  std::string pipeline;
  std::vector<std::string> inputs;
  std::string output;  // empty: stdout
  std::string masks;
  bool masks_preview = false;  // a colour <stem>.preview.png beside each mask
  std::string overlay;         // a picture per frame with the hypotheses drawn
  std::string overlay_format = "png";  // png (lossless, ~7 ms to encode a VGA frame) or jpg (~1 ms)
  std::size_t limit = 0;
  std::vector<std::string> overrides;
  std::string memory;  // overrides the descriptor's memory:
  std::string memory_spill;  // server stores: embedded store for scenes the server cannot take
  std::vector<std::string> memory_store;  // derived views stored too (normals, labels)
  std::string query;   // --query: plan the pipeline for it (when none is given), run, answer
  std::string from;    // replay: time range of the stored scenes (ISO 8601 UTC or ns since the epoch)
  std::string to;
  bool quiet = false;
  std::string profile;  // --profile: mean ms per annotator, JSON (percas plan --costs)
};

struct MemoryArguments {
  std::string action;  // stats, ls, show, export, import
  std::string uri;
  std::string id;         // show
  std::string directory;  // export, import
  std::string format = "bson";
  bool objects = false;   // ls --objects
};

struct SynthArguments {
  std::string out = "synthetic";
  int frames = 10;
  std::uint64_t seed = 1;
  int width = 640;
  int height = 480;
  int min_objects = 2;
  int max_objects = 6;
  bool no_flat = false;
  bool sequence = false;  // one table over time instead of independent scenes
  int event_every = 8;
  double look_alike_share = 0.4;  // with sequence: SequenceOptions::look_alike_share
  double pose_noise_mm = 0;   // with sequence: noise on the poses written to poses.txt
  double pose_noise_deg = 0;
  bool no_poses = false;      // with sequence: no poses.txt
  bool clutter = false;             // touching and stacked pairs (RandomClutterScene)
  double printed = 0;               // with clutter: share of pairs with a printed band on one object
  bool workpieces = false;          // place the built-in compound workpieces
  std::vector<std::string> models;  // [NAME=]FILE.obj meshes to place
  int max_models = 3;
};

struct ModelArguments {
  std::string action;   // add | ls
  std::string library;  // model library file
  std::string name;
  std::string file;     // .obj mesh or .pcd cloud
  double spacing = 0.004;
};

struct ColorModelArguments {
  std::vector<std::string> frames;  // .pcd clouds or colour images
  std::string masks;                // directory of <stem>.png 16-bit masks (PCDs may use their label field)
  std::string labels;               // mask value → label name YAML
  std::string output;
  std::string base = "default";     // default: learned labels replace or extend the built-in ones; none
  int min_samples = 50;
};

struct QueryArguments {
  std::string memory;  // memory URI
  std::string query;   // JSON text, or @FILE
  std::string source = "pcd";  // plan: what the frames come as
  std::string costs;           // plan: measured step costs (percas run --profile)
  std::vector<std::string> rules;  // Prolog rule files
  std::string map;                 // semantic map YAML: inside, expect
  std::vector<std::string> overrides;  // examine: STEP.PARAM=VALUE of the planned steps
  std::string pipeline;  // examine through the queue: the asynchronous pipeline whose workers do it
};

struct WorkerArguments {
  std::string memory;
  std::string pipeline;
  std::vector<std::string> overrides;
  std::string name;
  int concurrency = 1;
  double lease_s = 10;
  int max_failures = 3;
  int poll_ms = 200;
  bool until_idle = false;
  bool quiet = false;
};

struct JobsArguments {
  std::string action;  // stats, ls, retry, purge
  std::string memory;
  std::string state;   // ls --state
};

struct RenderArguments {
  std::string results;              // RESULTS.jsonl of percas run
  std::vector<std::string> inputs;  // the frames it ran on
  std::string out;                  // one <stem>.png per frame
  std::string masks;                // the run's --masks: object pixels (else boxes only)
  bool quiet = false;
};

struct ReportArguments {
  std::string results;
  std::string output = "report.html";
  std::string overlays;  // <stem>.png of --overlay or percas render: thumbnails
  std::string title;
};

struct ServeArguments {
  std::string memory;
  int port = 8080;  // 0: any free port (printed)
  std::string bind = "127.0.0.1";
  std::string map;  // semantic map for "inside" queries
  int threads = 8;  // a browser opens up to six connections
};

int Serve(const Registry& registry, const ServeArguments& args);
int Render(const Registry& registry, const RenderArguments& args);
int Report(const ReportArguments& args);
int Worker(const Registry& registry, const WorkerArguments& args);
int Jobs(const JobsArguments& args);
int Run(const Registry& registry, const RunArguments& args);
int RunForQuery(const Registry& registry, RunArguments args);
int QueryMemory(const Registry& registry, const QueryArguments& args);
int PlanForQuery(const Registry& registry, const QueryArguments& args);
int ColorModelLearn(const ColorModelArguments& args);
int Model(const ModelArguments& args);
int Synth(const SynthArguments& args);
int Memory(const Registry& registry, const MemoryArguments& args);
int Validate(const Registry& registry, const std::vector<std::string>& files);
int DescribeAnnotators(const Registry& registry);
int DescribeAnnotatorsMarkdown(const Registry& registry);
int DescribeTypes(const Registry& registry);
int DescribeAnnotator(const Registry& registry, const std::string& name);

}  // namespace percas::cli
