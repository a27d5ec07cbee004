#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "frame_json.h"
#include "percas/error.h"
#include "percas/io/frame_source.h"
#include "percas/io/image_io.h"
#include "percas/render/overlay.h"

namespace percas::cli {

// Draws a finished run: each JSON line over the frame it came from, read
// again from --input (matched by its source), with the run's masks when given.
int Render(const Registry& registry, const RenderArguments& args) {
  std::ifstream results(args.results);
  if (!results) throw IoError(args.results + ": cannot open");
  const auto source = OpenFrameSource(SourceConfig{}, args.inputs);
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < source->size(); ++i) {
    index_of[std::filesystem::weakly_canonical(source->source_of(i)).string()] = i;
  }
  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) throw IoError(args.out + ": cannot create the directory: " + ec.message());

  std::size_t drawn = 0, failed = 0, skipped_annotations = 0, line_number = 0;
  std::string line;
  while (std::getline(results, line)) {
    ++line_number;
    if (line.empty()) continue;
    const std::string where = args.results + ":" + std::to_string(line_number);
    try {
      // The source first: it names the frame to read.
      const auto doc = nlohmann::json::parse(line, nullptr, false);
      if (doc.is_discarded() || !doc.is_object() || !doc.contains("source") || !doc["source"].is_string()) {
        throw Error("not a line of percas run (a JSON object with \"source\")");
      }
      const std::string path = doc["source"].get<std::string>();
      const auto it = index_of.find(std::filesystem::weakly_canonical(path).string());
      if (it == index_of.end()) throw Error("frame " + path + " is not among the --input frames");
      Cas cas = source->Read(it->second);
      const auto stem = std::filesystem::path(cas.source()).stem().string();
      Image mask;
      if (!args.masks.empty()) {
        const auto mask_path = (std::filesystem::path(args.masks) / (stem + ".png")).string();
        if (std::filesystem::exists(mask_path)) mask = ReadDepthImage(mask_path);
      }
      skipped_annotations += RestoreFrameJson(line, registry, mask.empty() ? nullptr : &mask, cas);
      WriteImage((std::filesystem::path(args.out) / (stem + ".png")).string(), DrawOverlay(OverlaySceneOf(cas)));
      ++drawn;
    } catch (const std::exception& e) {
      ++failed;
      std::fprintf(stderr, "percas: %s: %s\n", where.c_str(), e.what());
    }
  }
  if (!args.quiet) {
    std::fprintf(stderr, "percas: %zu frames drawn to %s", drawn, args.out.c_str());
    if (failed) std::fprintf(stderr, ", %zu failed", failed);
    if (skipped_annotations) std::fprintf(stderr, "; %zu annotations of types no plugin registers left out", skipped_annotations);
    if (args.masks.empty()) std::fprintf(stderr, " (no --masks: boxes and labels only)");
    std::fprintf(stderr, "\n");
  }
  return failed ? kExitFailure : kExitOk;
}

}  // namespace percas::cli
