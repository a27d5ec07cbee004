// detect latency on memories of 10³ … 10⁵ (10⁶ with --sizes) remembered
// objects with a realistic attribute mix, on the embedded store: p50 and
// p95 per number of evidences, objects examined, and whether the answer is
// the reference scan's. Prints a markdown table.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>

#include "bench_objects.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/query/knowledge_base.h"
#include "percas/query/query.h"

namespace {

using namespace percas;
using bench::kColors, bench::kShapes, bench::kSizes, bench::MakeObject;
using Clock = std::chrono::steady_clock;

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// The same query in both front ends: the C++ builder's and a detect/2 goal.
struct BenchQuery {
  Query query = Query::Detect();
  std::string goal;
};

BenchQuery RandomQuery(int evidences, std::mt19937_64& rng) {
  BenchQuery q;
  const std::string color = kColors[rng() % kColors.size()];
  q.query.Where("color", color);
  q.goal = "detect([color:" + color;
  if (evidences >= 2) {
    const std::string shape = kShapes[rng() % kShapes.size()];
    q.query.Where("shape", shape);
    q.goal += ", shape:" + shape;
  }
  if (evidences >= 3) {
    const std::string region = "region_" + std::to_string(rng() % 20);
    q.query.Where("location", region);
    q.goal += ", location:" + region;
  }
  q.goal += "], Objects)";
  return q;
}

AttributeCatalogue BenchCatalogue() {
  AttributeCatalogue c;
  c.Add({"color", "percas.ColorLabels.colors", "ColorAnnotator", "", false, true, kColors});
  c.Add({"shape", "percas.ShapeLabel.shape", "ShapeAnnotator", "", false, false, kShapes});
  c.Add({"size", "percas.SizeLabel.size", "GeometryAnnotator", "", false, false, kSizes});
  c.Add({"volume_l", "percas.SizeLabel.volume_litres", "GeometryAnnotator", "", true, false, {}});
  c.Add({"location", "percas.SemanticLocation.location", "SemanticLocation", "", false, false, {}});
  c.Add({"model", "percas.ModelRecognition.model", "PsorrAnnotator", "", false, false, {}});
  return c;
}

void Fill(PerceptualMemory& writer, const std::vector<StoredObject>& objects) {
  for (std::size_t k = 0; k < objects.size(); k += 5000) {
    writer.PutObjects({objects.begin() + static_cast<std::ptrdiff_t>(k),
                       objects.begin() + static_cast<std::ptrdiff_t>(std::min(objects.size(), k + 5000))});
  }
}

// The file memory of `objects` in `dir`, kept from an earlier run when asked.
std::string FilledSqliteMemory(const std::vector<StoredObject>& objects, const std::string& dir, bool reuse) {
  const std::string path = dir + "/memory_" + std::to_string(objects.size()) + ".db";
  const bool kept = reuse && std::filesystem::exists(path);
  if (!kept) {
    std::filesystem::remove(path);
    std::filesystem::remove(path + "-wal");
    std::filesystem::remove(path + "-shm");
  }
  // A kept memory of an older schema is upgraded here: read-only, it would
  // be answered by scanning.
  auto writer = OpenMemory(path);
  if (!kept) Fill(*writer, objects);
  return path;
}

// The database percas_bench_query_<size> on `server`, filled when empty and
// kept otherwise; "" (said why) when it holds other objects.
std::string FilledMongoMemory(const std::vector<StoredObject>& objects, const std::string& server) {
  const std::string uri = server + "/percas_bench_query_" + std::to_string(objects.size());
  auto writer = OpenMemory(uri);
  const std::int64_t held = writer->Stats().objects;
  if (held == 0) {
    Fill(*writer, objects);
  } else if (held != static_cast<std::int64_t>(objects.size())) {
    std::fprintf(stderr, "percas_bench_query: %s holds %lld objects, not %zu: drop that database first\n",
                 RedactUri(uri).c_str(), static_cast<long long>(held), objects.size());
    return {};
  }
  return uri;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("detect latency on the embedded store by memory size");
  std::vector<int> sizes = {1000, 10000, 100000};
  int repeats = 200;
  std::string dir = (std::filesystem::temp_directory_path() / "percas_bench_query").string();
  app.add_option("--sizes", sizes, "remembered objects per memory")->delimiter(',')->capture_default_str();
  app.add_option("--repeats", repeats, "queries per evidence count")->capture_default_str();
  app.add_option("--dir", dir, "scratch directory for the memories")->capture_default_str();
  bool reuse = false;
  app.add_flag("--reuse", reuse, "keep a memory a previous run left in --dir (the objects are the same: fixed seed)");
  int prolog_max = 100000;
  app.add_option("--prolog-up-to", prolog_max, "also time detect/2 on memories up to this size (0: never)")
      ->capture_default_str();
  std::string mongodb;
  app.add_option("--mongodb", mongodb,
                 "also time the MongoDB store: a server URI without a database (mongodb://host:port); each size goes "
                 "into the database percas_bench_query_<size>, built when empty and kept");
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each row as it is measured: a large run may be stopped
  std::filesystem::create_directories(dir);

  const bool prolog = KnowledgeBase::Available() && prolog_max > 0;
  std::printf("| store | objects | evidences | p50 ms | p95 ms | answers p50 | examined p50 | scan p50 ms | same as "
              "scan | Prolog p50 ms | Prolog p95 ms | Prolog same |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  // Every size on SQLite, then every size on MongoDB when asked.
  std::vector<std::pair<std::string, int>> runs;
  for (const char* store : {"sqlite", "mongodb"}) {
    if (std::string(store) == "mongodb" && mongodb.empty()) continue;
    for (int n : sizes) runs.emplace_back(store, n);
  }
  for (const auto& [store, n] : runs) {
    std::mt19937_64 rng(42);
    std::vector<StoredObject> objects;
    objects.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) objects.push_back(MakeObject(i, rng));
    const std::string uri = store == "sqlite" ? FilledSqliteMemory(objects, dir, reuse)
                                              : FilledMongoMemory(objects, mongodb);
    if (uri.empty()) return 1;
    const auto memory = OpenMemory(uri, MemoryAccess::kReadOnly);
    std::unique_ptr<KnowledgeBase> kb;
    if (prolog && n <= prolog_max && store == "sqlite") {  // the same facts whatever the store
      const auto start = Clock::now();
      kb = std::make_unique<KnowledgeBase>(BenchCatalogue());
      for (const auto& o : objects) kb->Assert(o);
      std::fprintf(stderr, "asserted %d objects' facts in %.0f ms\n", n,
                   std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    }
    for (int evidences = 1; evidences <= 3; ++evidences) {
      std::vector<double> ms, scan_ms, answers, examined, prolog_ms;
      bool prolog_same = true;
      bool same = true;
      std::mt19937_64 qrng(7 + static_cast<std::uint64_t>(evidences));
      for (int r = -10; r < repeats; ++r) {  // the first ten warm the caches up
        const BenchQuery bq = RandomQuery(evidences, qrng);
        const Query& q = bq.query;
        const auto start = Clock::now();
        const ObjectQueryResult result = memory->FindObjects(q.detect());
        const double elapsed = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
        if (kb) {
          const auto prolog_start = Clock::now();
          const KnowledgeBaseAnswer answer = kb->Ask(bq.goal);
          const double prolog_elapsed = std::chrono::duration<double, std::milli>(Clock::now() - prolog_start).count();
          if (r >= 0) prolog_ms.push_back(prolog_elapsed);
          std::vector<std::string> a = answer.objects, b;
          for (const auto& m : result.objects) b.push_back(m.id);
          std::sort(a.begin(), a.end());
          std::sort(b.begin(), b.end());
          prolog_same = prolog_same && a == b;
        }
        if (r < 0) continue;
        ms.push_back(elapsed);
        answers.push_back(static_cast<double>(result.objects.size()));
        examined.push_back(static_cast<double>(result.examined));
        if (r < 20) {  // the reference scan, over objects already in memory
          const auto scan_start = Clock::now();
          const ObjectQueryResult reference = MatchObjects(objects, q.detect());
          scan_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - scan_start).count());
          same = same && reference.objects.size() == result.objects.size();
          for (std::size_t k = 0; same && k < result.objects.size(); ++k) {
            same = reference.objects[k].id == result.objects[k].id;
          }
        }
      }
      std::printf("| %s | %d | %d | %.2f | %.2f | %.0f | %.0f | %.2f | %s |", store.c_str(), n, evidences, Percentile(ms, 0.5),
                  Percentile(ms, 0.95), Percentile(answers, 0.5), Percentile(examined, 0.5), Percentile(scan_ms, 0.5),
                  same ? "yes" : "NO");
      if (kb) {
        std::printf(" %.2f | %.2f | %s |\n", Percentile(prolog_ms, 0.5), Percentile(prolog_ms, 0.95),
                    prolog_same ? "yes" : "NO");
      } else {
        std::printf(" – | – | – |\n");
      }
    }
  }
  return 0;
}
