// Object segmentation on labelled real frames, percas beside the PCL
// reference program (../shared/baseline) in the same run, both end to end
// from the PCD files on disk: each tool is started on the whole file list,
// writes one mask per frame, and is timed by the wall clock.
//
//   build/bin/percas_bench_real --baseline /tmp/percas-pcl-baseline/pcl_baseline
//   build/bin/percas_bench_real --real DIR --modes organized,lccp --unorganized
//
// Scoring is ../shared/tools/score_osd.py's definition, computed here: a
// true segment is a disjoint object part (label >= 20) of at least 300
// points, found when one reported segment overlaps it with IoU >= 0.5;
// point recall / precision credit each true segment with its points inside
// its best-overlapping reported segment (Richtsfeld et al.). Prints figures
// only; targets are compared in docs/benchmarks.md.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "percas/error.h"
#include "percas/io/image_io.h"
#include "percas/io/natural_order.h"
#include "percas/io/pcd_io.h"

namespace {

namespace fs = std::filesystem;
using namespace percas;

constexpr std::int64_t kMinTruePoints = 300;

struct Score {
  int frames = 0, true_segments = 0, found = 0, reported = 0, reported_ok = 0;
  std::int64_t true_points = 0, credited_points = 0, reported_points = 0;
  void Add(const Score& o) {
    frames += o.frames;
    true_segments += o.true_segments;
    found += o.found;
    reported += o.reported;
    reported_ok += o.reported_ok;
    true_points += o.true_points;
    credited_points += o.credited_points;
    reported_points += o.reported_points;
  }
  static double Ratio(double a, double b) { return b > 0 ? a / b : 0.0; }
  double segment_recall() const { return Ratio(found, true_segments); }
  double segment_precision() const { return Ratio(reported_ok, reported); }
  double point_recall() const { return Ratio(static_cast<double>(credited_points), static_cast<double>(true_points)); }
  double point_precision() const {
    return Ratio(static_cast<double>(credited_points), static_cast<double>(reported_points));
  }
};

struct Frame {
  std::string path, stem, category;
  std::vector<std::uint32_t> labels;  // per point, as in the file
};

// mOSD's categories by scene number (the dataset's README); other data sets
// are one category.
std::string CategoryOf(const std::string& stem) {
  static const std::regex learn("learn(\\d+)"), test("test(\\d+)");
  std::smatch m;
  if (std::regex_match(stem, m, learn)) {
    const int n = std::stoi(m[1]);
    return n <= 16 ? "boxes" : n <= 24 ? "stacked" : n <= 32 ? "occluded" : "cylindric";
  }
  if (std::regex_match(stem, m, test)) {
    const int n = std::stoi(m[1]);
    return n <= 15 ? "boxes" : n <= 23 ? "stacked" : n <= 30 ? "occluded" : n <= 42 ? "cylindric" : n <= 54 ? "mixed" : "complex";
  }
  return "all";
}

// Lists, for one frame, what the figures count against a method: each true
// segment not found (its size, best IoU, the reported segments covering it)
// and each reported segment that matches none.
void PrintMisses(const std::string& stem, const std::map<std::uint32_t, std::int64_t>& true_size,
                 const std::map<std::uint16_t, std::int64_t>& reported_size,
                 const std::map<std::pair<std::uint32_t, std::uint16_t>, std::int64_t>& overlap,
                 const std::map<std::uint16_t, bool>& matched, const std::map<std::uint32_t, double>& best_iou) {
  for (const auto& [label, size] : true_size) {
    if (size < kMinTruePoints || best_iou.at(label) >= 0.5) continue;
    std::string covered;
    std::int64_t unreported = size;
    for (auto it = overlap.lower_bound({label, 0}); it != overlap.end() && it->first.first == label; ++it) {
      covered += " " + std::to_string(it->first.second) + ":" + std::to_string(it->second) + "/" +
                 std::to_string(reported_size.at(it->first.second));
      unreported -= it->second;
    }
    std::printf("  %-10s missed  label %u, %lld points, best IoU %.2f; unreported %lld; in reported (id:shared/size)%s\n",
                stem.c_str(), label, static_cast<long long>(size), best_iou.at(label),
                static_cast<long long>(unreported), covered.c_str());
  }
  for (const auto& [id, size] : reported_size) {
    if (matched.count(id)) continue;
    std::string truth;
    std::int64_t background = size;
    for (const auto& [key, n] : overlap) {
      if (key.second != id) continue;
      truth += " " + std::to_string(key.first) + ":" + std::to_string(n);
      background -= n;
    }
    std::printf("  %-10s spurious reported %u, %lld points; table/background %lld; labels%s\n", stem.c_str(), id,
                static_cast<long long>(size), static_cast<long long>(background), truth.c_str());
  }
}

Score ScoreMask(const std::vector<std::uint32_t>& truth, const std::vector<std::uint16_t>& mask,
                const std::string* misses_of = nullptr) {
  Score s;
  s.frames = 1;
  std::map<std::uint32_t, std::int64_t> true_size;
  std::map<std::uint16_t, std::int64_t> reported_size;
  std::map<std::pair<std::uint32_t, std::uint16_t>, std::int64_t> overlap;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] >= 20) ++true_size[truth[i]];
    if (mask[i] > 0) ++reported_size[mask[i]];
    if (truth[i] >= 20 && mask[i] > 0) ++overlap[{truth[i], mask[i]}];
  }
  s.reported = static_cast<int>(reported_size.size());
  for (const auto& [k, n] : reported_size) s.reported_points += n;
  std::map<std::uint16_t, bool> matched;
  std::map<std::uint32_t, double> best_iou_of;
  for (const auto& [label, size] : true_size) {
    if (size < kMinTruePoints) continue;
    ++s.true_segments;
    s.true_points += size;
    double best_iou = 0;
    std::uint16_t best = 0;
    std::int64_t best_in = 0;
    for (auto it = overlap.lower_bound({label, 0}); it != overlap.end() && it->first.first == label; ++it) {
      const double iou = static_cast<double>(it->second) /
                         static_cast<double>(size + reported_size[it->first.second] - it->second);
      if (iou > best_iou) {
        best_iou = iou;
        best = it->first.second;
        best_in = it->second;
      }
    }
    s.credited_points += best_in;
    best_iou_of[label] = best_iou;
    if (best_iou >= 0.5) {
      ++s.found;
      matched[best] = true;
    }
  }
  s.reported_ok = static_cast<int>(matched.size());
  if (misses_of) PrintMisses(*misses_of, true_size, reported_size, overlap, matched, best_iou_of);
  return s;
}

std::vector<std::uint16_t> ReadMask(const std::string& path, std::size_t points) {
  std::vector<std::uint16_t> mask(points, 0);
  if (!fs::exists(path)) return mask;
  const Image image = ReadDepthImage(path);
  if (static_cast<std::size_t>(image.width()) * static_cast<std::size_t>(image.height()) != points) return mask;
  for (int v = 0; v < image.height(); ++v) {
    const auto* row = image.row<std::uint16_t>(v);
    std::copy(row, row + image.width(), mask.begin() + static_cast<std::ptrdiff_t>(v) * image.width());
  }
  return mask;
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs a shell command; returns its wall time in seconds and its stdout.
double Run(const std::string& command, std::string* output) {
  const auto start = std::chrono::steady_clock::now();
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw IoError("cannot run: " + command);
  std::string out;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe)) out += buffer;
  const int status = pclose(pipe);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (status != 0) throw IoError("failed (status " + std::to_string(status) + "): " + command);
  if (output) *output = out;
  return seconds;
}

struct Method {
  std::string name;
  std::map<std::string, Score> by_category;
  Score total;
  double wall_s = 0;
  std::string note;
};

void ScoreMethod(Method& method, const std::vector<Frame>& frames, const std::string& mask_dir, bool misses,
                 const std::vector<std::vector<int>>* unorganized_index = nullptr) {
  if (misses) std::printf("\n%s: what is missed or spurious\n", method.name.c_str());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Frame& frame = frames[f];
    std::vector<std::uint16_t> mask;
    if (unorganized_index) {
      // Masks of the unorganized copies: pixel k is the k-th valid point.
      const auto& index = (*unorganized_index)[f];
      const auto compact = ReadMask((fs::path(mask_dir) / (frame.stem + ".png")).string(), index.size());
      mask.assign(frame.labels.size(), 0);
      for (std::size_t k = 0; k < index.size(); ++k) mask[static_cast<std::size_t>(index[k])] = compact[k];
    } else {
      mask = ReadMask((fs::path(mask_dir) / (frame.stem + ".png")).string(), frame.labels.size());
    }
    const Score s = ScoreMask(frame.labels, mask, misses ? &frame.stem : nullptr);
    method.by_category[frame.category].Add(s);
    method.total.Add(s);
  }
}

void Print(const std::vector<Method>& methods, std::size_t frames) {
  std::printf("\n%-28s %-10s %6s %8s %8s %8s %8s %10s\n", "method", "category", "frames", "seg_rec", "seg_prec",
              "pt_rec", "pt_prec", "wall ms/fr");
  for (const auto& m : methods) {
    for (const auto& [category, s] : m.by_category) {
      std::printf("%-28s %-10s %6d %8.3f %8.3f %8.3f %8.3f\n", m.name.c_str(), category.c_str(), s.frames,
                  s.segment_recall(), s.segment_precision(), s.point_recall(), s.point_precision());
    }
    const Score& s = m.total;
    std::printf("%-28s %-10s %6d %8.3f %8.3f %8.3f %8.3f %10.1f   (%d/%d segments, %d reported)%s\n", m.name.c_str(),
                "ALL", s.frames, s.segment_recall(), s.segment_precision(), s.point_recall(), s.point_precision(),
                1000.0 * m.wall_s / static_cast<double>(frames), s.found, s.true_segments, s.reported,
                m.note.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Object segmentation on labelled real frames: percas beside the PCL reference program"};
  const char* shared = std::getenv("PERCAS_SHARED_DATA");
  const std::string data = shared ? std::string(shared) : std::string(PERCAS_SOURCE_DIR) + "/../shared/data";
  std::vector<std::string> dirs;
  std::string baseline;
  std::string modes = "organized,lccp";
  std::string pipeline = std::string(PERCAS_SOURCE_DIR) + "/pipelines/tabletop.yaml";
  std::string percas_cli = std::string(PERCAS_BINARY_DIR) + "/bin/percas";
  std::string work = (fs::temp_directory_path() / "percas_bench_real").string();
  bool unorganized = false;
  bool misses = false;
  int limit = 0;
  app.add_option("--real", dirs, "directories of labelled PCD files (label field: mOSD's convention)");
  app.add_option("--baseline", baseline, "the PCL reference program (../shared/baseline/build.sh prints its path)");
  app.add_option("--modes", modes, "the reference program's modes to run, comma-separated")->capture_default_str();
  app.add_option("--pipeline", pipeline, "percas pipeline descriptor")->capture_default_str();
  app.add_option("--percas", percas_cli, "the percas CLI")->capture_default_str();
  app.add_option("--work", work, "directory for masks and converted frames")->capture_default_str();
  app.add_flag("--unorganized", unorganized, "also run percas on unorganized copies of the frames (NaNs dropped)");
  app.add_flag("--misses", misses,
               "list each missed true segment and each spurious reported one, per frame and method");
  app.add_option("--limit", limit, "only the first N frames")->check(CLI::Range(0, 1000000));
  CLI11_PARSE(app, argc, argv);
  if (dirs.empty()) dirs.push_back(data + "/real/mosd-learn");

  try {
    std::vector<Frame> frames;
    for (const auto& dir : dirs) {
      if (!fs::is_directory(dir)) {
        std::printf("percas_bench_real: %s is not present; nothing measured\n", dir.c_str());
        return 0;
      }
      std::vector<std::string> paths;
      for (const auto& e : fs::directory_iterator(dir)) {
        if (e.path().extension() == ".pcd") paths.push_back(e.path().string());
      }
      std::sort(paths.begin(), paths.end(), [](const auto& a, const auto& b) { return NaturalLess(a, b); });
      for (const auto& p : paths) {
        if (limit > 0 && static_cast<int>(frames.size()) >= limit) break;
        Frame f;
        f.path = p;
        f.stem = fs::path(p).stem().string();
        f.category = CategoryOf(f.stem);
        PointCloud cloud = ReadPcd(p);
        if (!cloud.has_labels()) throw ConfigError(p + ": no label field to score against");
        f.labels = cloud.labels();
        frames.push_back(std::move(f));
      }
    }
    if (frames.empty()) throw ConfigError("no labelled PCD files");
    fs::remove_all(work);
    fs::create_directories(work);
    std::string file_list;
    for (const auto& f : frames) file_list += " " + Quote(f.path);
    const std::string warm_list = " " + Quote(frames.front().path);

    std::vector<Method> methods;
    // Each tool is run once on one frame first: page faults and plugin
    // loading of a cold start are not the steady rate.
    auto percas_command = [&](const std::string& inputs, const std::string& out) {
      return Quote(percas_cli) + " run " + Quote(pipeline) + " -q -i" + inputs + " --masks " + Quote(out) + " -o " +
             Quote(out + ".jsonl") + " 2>" + Quote(out + ".log");
    };
    Run(percas_command(warm_list, work + "/warmup"), nullptr);
    Method percas{"percas " + fs::path(pipeline).stem().string(), {}, {}, 0, ""};
    percas.wall_s = Run(percas_command(file_list, work + "/percas"), nullptr);
    ScoreMethod(percas, frames, work + "/percas", misses);
    methods.push_back(percas);

    if (unorganized) {
      // Unorganized copies: valid points only, in raster order, labels kept.
      std::vector<std::vector<int>> index(frames.size());
      std::string list;
      fs::create_directories(work + "/unorganized_pcd");
      for (std::size_t f = 0; f < frames.size(); ++f) {
        const PointCloud cloud = ReadPcd(frames[f].path);
        std::vector<int>& keep = index[f];
        for (std::size_t i = 0; i < cloud.size(); ++i) {
          if (PointCloud::IsValid(cloud.positions()[i])) keep.push_back(static_cast<int>(i));
        }
        PointCloud flat(static_cast<int>(keep.size()), 1);
        if (cloud.has_colors()) flat.EnableColors();
        for (std::size_t k = 0; k < keep.size(); ++k) {
          flat.positions()[k] = cloud.positions()[static_cast<std::size_t>(keep[k])];
          if (cloud.has_colors()) flat.colors()[k] = cloud.colors()[static_cast<std::size_t>(keep[k])];
        }
        const std::string out = work + "/unorganized_pcd/" + frames[f].stem + ".pcd";
        WritePcd(out, flat, PcdEncoding::kBinary);
        list += " " + Quote(out);
      }
      Method m{"percas, unorganized copies", {}, {}, 0, ""};
      m.wall_s = Run(percas_command(list, work + "/percas_unorganized"), nullptr);
      ScoreMethod(m, frames, work + "/percas_unorganized", misses, &index);
      methods.push_back(m);
    }

    if (!baseline.empty()) {
      std::stringstream split(modes);
      for (std::string mode; std::getline(split, mode, ',');) {
        const std::string out = work + "/pcl_" + mode;
        Run(Quote(baseline) + " --mode " + mode + " --masks " + Quote(work + "/warmup_" + mode) + warm_list +
                " >/dev/null 2>&1",
            nullptr);
        std::string printed;
        Method m{"PCL reference, " + mode, {}, {}, 0, ""};
        m.wall_s = Run(Quote(baseline) + " --mode " + mode + " --masks " + Quote(out) + file_list + " 2>/dev/null",
                       &printed);
        std::smatch median;
        static const std::regex median_line("median total_ms ([0-9.]+)");
        if (std::regex_search(printed, median, median_line)) m.note = "  (its own median, reading excluded: " + median[1].str() + " ms)";
        ScoreMethod(m, frames, out, misses);
        methods.push_back(m);
      }
    } else {
      std::printf("(no --baseline: the PCL reference program is not run)\n");
    }

    std::printf("object segmentation, %zu labelled real frames from %s\n", frames.size(), dirs.front().c_str());
    std::printf("true segment: object part (label >= 20) of >= %lld points, found at IoU >= 0.5; wall time from the "
                "files on disk to the masks, per frame\n",
                static_cast<long long>(kMinTruePoints));
    Print(methods, frames.size());
    for (const auto& m : methods) {
      if (m.name.rfind("PCL reference, organized", 0) == 0 && m.wall_s > 0) {
        std::printf("\nwall-time ratio percas / PCL organized: %.2f\n", methods.front().wall_s / m.wall_s);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "percas_bench_real: %s\n", e.what());
    return 1;
  }
  return 0;
}
