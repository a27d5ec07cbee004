// percas serve over real HTTP, and its page in a real headless browser.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <thread>

#include "support/test_support.h"
// After Eigen (through test_support.h): resolv.h, which httplib pulls in, defines `_res`.
#include <httplib.h>

namespace percas {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// A `percas serve` process on a free port.
struct Server {
  pid_t pid = -1;
  int port = 0;
  std::string log;

  static Server Start(const std::vector<std::string>& args, const std::string& log_path) {
    Server s;
    s.log = log_path;
    const std::string binary = test::BinaryDir() + "/bin/percas";
    s.pid = fork();
    if (s.pid == 0) {
      const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, STDERR_FILENO);
      std::vector<char*> argv{const_cast<char*>(binary.c_str()), const_cast<char*>("serve")};
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
    for (int i = 0; i < 200 && s.port == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const std::string text = test::ReadTextFile(log_path);
      const auto at = text.find("at http://127.0.0.1:");
      if (at != std::string::npos) s.port = std::stoi(text.substr(at + 20));
    }
    return s;
  }
  // SIGTERM; the exit status (-1 when it did not exit by itself).
  int Stop() {
    if (pid <= 0) return -1;
    kill(pid, SIGTERM);
    int status = 0;
    for (int i = 0; i < 100; ++i) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    pid = -1;
    return -1;
  }
};

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class Serve : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(test::TempDir("serve"));
    const auto made = test::RunTool("percas", {"synth", "--sequence", "--out", *dir_ + "/seq", "-n", "6", "--seed", "3",
                                               "--min-objects", "5", "--max-objects", "6", "--width", "320", "--height", "240"});
    ASSERT_EQ(made.exit_code, 0) << made.err;
    const auto run = test::RunTool("percas", {"run", "tabletop", "-i", *dir_ + "/seq/rgbd", "--memory", Memory(), "-o",
                                              *dir_ + "/results.jsonl", "-q"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    std::ifstream in(*dir_ + "/results.jsonl");
    lines_ = new std::vector<json>;
    for (std::string line; std::getline(in, line);) lines_->push_back(json::parse(line));
    memory_bytes_ = new std::string(FileBytes(*dir_ + "/mem.db"));
    server_ = new Server(Server::Start({Memory(), "--port", "0"}, *dir_ + "/serve.log"));
    ASSERT_GT(server_->port, 0) << test::ReadTextFile(*dir_ + "/serve.log");
  }
  static void TearDownTestSuite() {
    if (server_) server_->Stop();
    delete server_;
    delete lines_;
    delete memory_bytes_;
    delete dir_;
  }
  static std::string Memory() { return "sqlite:" + *dir_ + "/mem.db"; }

  static httplib::Result Get(const std::string& path) {
    httplib::Client client("127.0.0.1", server_->port);
    client.set_read_timeout(30, 0);
    return client.Get(path.c_str());
  }
  static json GetJson(const std::string& path, int status = 200) {
    const auto r = Get(path);
    EXPECT_TRUE(r) << path;
    if (!r) return json();
    EXPECT_EQ(r->status, status) << path << ": " << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json") << path;
    return json::parse(r->body);
  }
  static httplib::Result Post(const std::string& path, const std::string& body) {
    httplib::Client client("127.0.0.1", server_->port);
    client.set_read_timeout(30, 0);
    return client.Post(path.c_str(), body, "application/json");
  }
  static std::set<std::string> RunIdentities() {
    std::set<std::string> ids;
    for (const auto& line : *lines_) {
      for (const auto& o : line["objects"]) {
        if (o["identity"].is_string()) ids.insert(o["identity"].get<std::string>());
      }
    }
    return ids;
  }

  static std::string* dir_;
  static std::vector<json>* lines_;
  static std::string* memory_bytes_;
  static Server* server_;
};
std::string* Serve::dir_ = nullptr;
std::vector<json>* Serve::lines_ = nullptr;
std::string* Serve::memory_bytes_ = nullptr;
Server* Serve::server_ = nullptr;

TEST_F(Serve, ListensOnLoopbackByDefaultAndSummarisesTheMemory) {
  EXPECT_NE(test::ReadTextFile(server_->log).find("at http://127.0.0.1:"), std::string::npos);
  const json m = GetJson("/api/memory");
  EXPECT_EQ(m["scenes"], lines_->size());
  EXPECT_EQ(m["objects"], RunIdentities().size());
}

TEST_F(Serve, ScenesAreListedByTimeWithLimitsRangesAndOrder) {
  const json all = GetJson("/api/scenes");
  ASSERT_EQ(all["scenes"].size(), lines_->size());
  EXPECT_FALSE(all["more"].get<bool>());
  for (std::size_t i = 0; i < lines_->size(); ++i) {
    EXPECT_EQ(all["scenes"][i]["time_ns"], (*lines_)[i]["stamp_ns"]);
    EXPECT_EQ(all["scenes"][i]["hypotheses"], (*lines_)[i]["objects"].size());
  }
  const json two = GetJson("/api/scenes?limit=2");
  EXPECT_EQ(two["scenes"].size(), 2u);
  EXPECT_TRUE(two["more"].get<bool>());
  const json newest = GetJson("/api/scenes?order=desc&limit=2");
  ASSERT_EQ(newest["scenes"].size(), 2u);
  EXPECT_EQ(newest["scenes"][0]["id"], all["scenes"][lines_->size() - 1]["id"]);
  const std::int64_t from = all["scenes"][2]["time_ns"], to = all["scenes"][4]["time_ns"];
  const json range = GetJson("/api/scenes?from=" + std::to_string(from) + "&to=" + std::to_string(to));
  ASSERT_EQ(range["scenes"].size(), 3u);
  EXPECT_EQ(range["scenes"][0]["id"], all["scenes"][2]["id"]);
}

TEST_F(Serve, OneSceneIsTheLineThatTheRunPrintedForIt) {
  const json all = GetJson("/api/scenes");
  for (std::size_t i = 0; i < lines_->size(); ++i) {
    const json scene = GetJson("/api/scenes/" + all["scenes"][i]["id"].get<std::string>());
    const json& frame = scene["frame"];
    const json& line = (*lines_)[i];
    ASSERT_EQ(frame["objects"].size(), line["objects"].size()) << i;
    for (std::size_t k = 0; k < line["objects"].size(); ++k) {
      EXPECT_EQ(frame["objects"][k]["identity"], line["objects"][k]["identity"]);
      EXPECT_EQ(frame["objects"][k]["points"], line["objects"][k]["points"]);
      EXPECT_EQ(frame["objects"][k]["color"], line["objects"][k]["color"]);
    }
    EXPECT_EQ(scene["pipeline"], "tabletop");
    EXPECT_EQ(frame["timing_ms"]["normals"], line["timing_ms"]["normals"]);
  }
}

cv::Mat Png(const httplib::Result& r) {
  if (!r || r->status != 200) return {};
  const std::vector<unsigned char> bytes(r->body.begin(), r->body.end());
  return cv::imdecode(bytes, cv::IMREAD_COLOR);
}

TEST_F(Serve, SceneImagesArePngsOfThePictureWithOrWithoutOverlay) {
  const json all = GetJson("/api/scenes");
  const std::string id = all["scenes"][1]["id"];
  const auto plain = Get("/api/scenes/" + id + "/image.png?overlay=0");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->get_header_value("Content-Type"), "image/png");
  const cv::Mat picture = Png(plain);
  const cv::Mat frame = cv::imread(fs::path((*lines_)[1]["source"].get<std::string>()).string(), cv::IMREAD_COLOR);
  ASSERT_EQ(picture.size(), frame.size());
  EXPECT_EQ(cv::norm(picture, frame, cv::NORM_INF), 0);  // the stored colour view, lossless
  const cv::Mat overlay = Png(Get("/api/scenes/" + id + "/image.png"));
  ASSERT_EQ(overlay.size(), frame.size());
  EXPECT_GT(cv::norm(overlay, frame, cv::NORM_L1), 0);
  const cv::Mat thumb = Png(Get("/api/scenes/" + id + "/image.png?width=160"));
  EXPECT_EQ(thumb.cols, 160);
  EXPECT_EQ(thumb.rows, 120);
  const std::string first = (*lines_)[1]["objects"][0]["id"];
  const cv::Mat crop = Png(Get("/api/scenes/" + id + "/image.png?crop=" + first));
  ASSERT_FALSE(crop.empty());
  EXPECT_LT(crop.cols * crop.rows, frame.cols * frame.rows / 2);
}

TEST_F(Serve, ObjectsAreTheRemembersIdentitiesFilteredByState) {
  const json any = GetJson("/api/objects?state=any");
  std::set<std::string> ids;
  for (const auto& o : any["objects"]) ids.insert(o["identity"].get<std::string>());
  EXPECT_EQ(ids, RunIdentities());
  const json present = GetJson("/api/objects?state=present");
  for (const auto& o : present["objects"]) EXPECT_EQ(o["state"], "present");
  EXPECT_LE(present["objects"].size(), any["objects"].size());
  // Pages of the same ranked list (most recently seen first).
  const json first = GetJson("/api/objects?state=any&limit=2"), next = GetJson("/api/objects?state=any&limit=2&offset=2");
  ASSERT_EQ(first["objects"].size(), 2u);
  EXPECT_TRUE(first["more"].get<bool>());
  EXPECT_EQ(first["objects"][0]["identity"], any["objects"][0]["identity"]);
  EXPECT_EQ(next["objects"][0]["identity"], any["objects"][2]["identity"]);
  EXPECT_FALSE(GetJson("/api/objects?state=any&offset=" + std::to_string(ids.size() - 1))["more"].get<bool>());
}

TEST_F(Serve, AnObjectsSightingsAreTheFramesHoldingItsIdentity) {
  const std::string id = *RunIdentities().begin();
  std::vector<std::int64_t> frames;  // newest first
  for (auto it = lines_->rbegin(); it != lines_->rend(); ++it) {
    for (const auto& o : (*it)["objects"]) {
      if (o["identity"] == id) frames.push_back((*it)["stamp_ns"].get<std::int64_t>());
    }
  }
  const json doc = GetJson("/api/objects/" + id);
  EXPECT_EQ(doc["object"]["identity"], id);
  ASSERT_EQ(doc["sightings"].size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(doc["sightings"][i]["time_ns"], frames[i]);
    EXPECT_EQ(doc["sightings"][i]["world_position"].size(), 3u);  // the sequence has camera poses
  }
  const json one = GetJson("/api/objects/" + id + "?limit=1");
  EXPECT_EQ(one["scenes_looked_at"], 1);
}

TEST_F(Serve, QueriesGiveTheAnswerPercasQueryGives) {
  const std::string color = GetJson("/api/objects?state=any")["objects"][0]["color"][0];
  const std::string query = R"({"detect": {"color": ")" + color + R"(", "state": "any"}})";
  const auto r = Post("/api/query", query);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const auto cli = test::RunTool("percas", {"query", Memory(), query});
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  std::vector<std::string> served, asked;
  const json served_answer = json::parse(r->body), asked_answer = json::parse(cli.out);
  for (const auto& o : served_answer["objects"]) served.push_back(o["identity"]);
  for (const auto& o : asked_answer["objects"]) asked.push_back(o["identity"]);
  EXPECT_FALSE(served.empty()) << query << " -> " << r->body;
  EXPECT_EQ(served, asked);
}

TEST_F(Serve, BadRequestsAreJsonErrorsAndTheServerKeepsServing) {
  struct Case {
    std::string path;
    int status;
    std::string message;
  };
  const std::vector<Case> cases{
      {"/api/scenes?limit=abc", 400, "limit 'abc': expected an integer"},
      {"/api/scenes?limit=0", 400, "limit 0: out of range [1, 10000]"},
      {"/api/scenes?from=1e9", 400, "from '1e9': expected an integer"},
      {"/api/scenes?order=up", 400, "order 'up': expected asc or desc"},
      {"/api/scenes/zzz", 400, "scene id 'zzz': expected 24 hex digits"},
      {"/api/scenes/000000000000000000000000", 404, "no scene 000000000000000000000000"},
      {"/api/scenes/000000000000000000000000/image.png", 404, "no scene"},
      {"/api/scenes/zzz/image.png?overlay=yes", 400, "overlay 'yes': expected 0 or 1"},
      {"/api/objects?state=lost", 400, "state 'lost': expected present, occluded, gone or any"},
      {"/api/objects?limit=-5", 400, "limit -5: out of range [1, 10000]"},
      {"/api/objects?offset=x", 400, "offset 'x': expected an integer"},
      {"/api/objects/obj-none", 404, "no object obj-none"},
      {"/api/nothing", 404, "no such resource: GET /api/nothing"},
  };
  for (const auto& c : cases) {
    const json error = GetJson(c.path, c.status);
    EXPECT_NE(error.value("error", "").find(c.message), std::string::npos) << c.path << ": " << error.dump();
  }
  const json all = GetJson("/api/scenes");
  const json crop = GetJson("/api/scenes/" + all["scenes"][0]["id"].get<std::string>() + "/image.png?crop=h99", 404);
  EXPECT_NE(crop["error"].get<std::string>().find("has no hypothesis h99"), std::string::npos);

  for (const auto& [body, message] : std::vector<std::pair<std::string, std::string>>{
           {"not json", "the body is not a JSON object"},
           {R"({"examine": {"object": "x", "attributes": ["pose"]}})", "only detect queries"},
           {R"({"detect": {"colour": "red"}})", "colour"}}) {
    const auto r = Post("/api/query", body);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << body;
    EXPECT_NE(json::parse(r->body)["error"].get<std::string>().find(message), std::string::npos) << r->body;
  }
  httplib::Client client("127.0.0.1", server_->port);
  const auto deleted = client.Delete("/api/scenes");
  ASSERT_TRUE(deleted);
  EXPECT_EQ(deleted->status, 405);
  EXPECT_EQ(GetJson("/api/memory")["scenes"], lines_->size());
}

TEST_F(Serve, NeverWritesTheMemory) {
  // Every kind of request first, then the file compared byte for byte.
  const json all = GetJson("/api/scenes");
  GetJson("/api/scenes/" + all["scenes"][0]["id"].get<std::string>());
  Get("/api/scenes/" + all["scenes"][0]["id"].get<std::string>() + "/image.png");
  GetJson("/api/objects?state=any");
  GetJson("/api/objects/" + *RunIdentities().begin());
  Post("/api/query", R"({"detect": {"state": "any"}})");
  EXPECT_TRUE(FileBytes(*dir_ + "/mem.db") == *memory_bytes_);
}

TEST_F(Serve, ServesThePageAndStopsCleanlyOnSigterm) {
  const auto page = Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<script src=\"/app.js\">"), std::string::npos);
  const auto script = Get("/app.js");
  ASSERT_TRUE(script);
  EXPECT_NE(script->body.find("/api/objects"), std::string::npos);
  // Nothing from a CDN: the only URL is the SVG namespace, a name never fetched.
  std::string rest = script->body;
  for (auto at = rest.find("http://www.w3.org/2000/svg"); at != std::string::npos; at = rest.find("http://www.w3.org/2000/svg")) {
    rest.erase(at, 26);
  }
  EXPECT_EQ(rest.find("http://"), std::string::npos);
  EXPECT_EQ(rest.find("https://"), std::string::npos);

  Server other = Server::Start({Memory(), "--port", "0"}, *dir_ + "/other.log");
  ASSERT_GT(other.port, 0);
  EXPECT_EQ(other.Stop(), 0);
  EXPECT_NE(test::ReadTextFile(*dir_ + "/other.log").find("percas: stopped"), std::string::npos);
  const auto missing = test::RunTool("percas", {"serve", "sqlite:" + *dir_ + "/none.db", "--port", "0"});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("none.db"), std::string::npos) << missing.err;
}

// The same memory moved to the MongoDB test server serves the same answers.
TEST_F(Serve, AMongoDbMemoryServesTheSameScenesAndObjects) {
  const std::string uri = test::TestDatabaseUri("serve");
  if (uri.empty()) GTEST_SKIP() << "no MongoDB server for this test run (scripts/test-mongodb.sh)";
  ASSERT_EQ(test::RunTool("percas", {"memory", "export", Memory(), *dir_ + "/export"}).exit_code, 0);
  const auto imported = test::RunTool("percas", {"memory", "import", uri, *dir_ + "/export"});
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  Server mongo = Server::Start({uri, "--port", "0"}, *dir_ + "/mongo.log");
  ASSERT_GT(mongo.port, 0) << test::ReadTextFile(*dir_ + "/mongo.log");
  httplib::Client client("127.0.0.1", mongo.port);
  client.set_read_timeout(30, 0);
  for (const std::string path : {"/api/scenes", "/api/objects?state=any"}) {
    const auto theirs = client.Get(path.c_str());
    ASSERT_TRUE(theirs);
    ASSERT_EQ(theirs->status, 200) << theirs->body;
    json a = json::parse(theirs->body), b = GetJson(path);
    if (path == "/api/scenes") {
      ASSERT_EQ(a["scenes"].size(), b["scenes"].size());
      for (std::size_t i = 0; i < a["scenes"].size(); ++i) {
        EXPECT_EQ(a["scenes"][i]["id"], b["scenes"][i]["id"]);
        EXPECT_EQ(a["scenes"][i]["hypotheses"], b["scenes"][i]["hypotheses"]);
      }
    } else {
      ASSERT_EQ(a["objects"].size(), b["objects"].size());
      for (std::size_t i = 0; i < a["objects"].size(); ++i) EXPECT_EQ(a["objects"][i]["identity"], b["objects"][i]["identity"]);
    }
  }
  const std::string id = GetJson("/api/scenes")["scenes"][0]["id"];
  const auto image = client.Get(("/api/scenes/" + id + "/image.png?overlay=0").c_str());
  ASSERT_TRUE(image);
  EXPECT_EQ(image->status, 200);
  EXPECT_EQ(image->body, Get("/api/scenes/" + id + "/image.png?overlay=0")->body);
  EXPECT_EQ(mongo.Stop(), 0);
}

// Debian's chromium loads the page against the memory, runs its script and
// shows every remembered object; the screenshots go to the build tree
// (docs/pictures.md shows copies).
TEST_F(Serve, TheBrowserShowsEveryRememberedObject) {
  const std::string chromium = test::FindOnPath("chromium");
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs it)";
  const std::string base = "http://127.0.0.1:" + std::to_string(server_->port) + "/";
  // coreutils' timeout: a browser that hangs fails the test instead of the run.
  const std::vector<std::string> flags{"120", chromium, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=4000",
                                       "--window-size=1280,900"};
  auto args = flags;
  args.insert(args.end(), {"--dump-dom", base + "#/objects"});
  const auto dom = test::RunProgram(test::FindOnPath("timeout"), args);
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  for (const auto& id : RunIdentities()) {
    EXPECT_NE(dom.out.find("data-object=\"" + id + "\""), std::string::npos) << id << " not in the page";
  }
  EXPECT_EQ(dom.out.find("id=\"error\""), std::string::npos);

  // One scene: its hypotheses, each with its annotations folded in.
  const json scenes = GetJson("/api/scenes");
  auto scene_args = flags;
  scene_args.insert(scene_args.end(), {"--dump-dom", base + "#/scene/" + scenes["scenes"][2]["id"].get<std::string>()});
  const auto scene_dom = test::RunProgram(test::FindOnPath("timeout"), scene_args);
  ASSERT_EQ(scene_dom.exit_code, 0) << scene_dom.err;
  EXPECT_NE(scene_dom.out.find("<table id=\"hypotheses\">"), std::string::npos);
  std::size_t folded = 0;
  for (auto at = scene_dom.out.find("<details>"); at != std::string::npos; at = scene_dom.out.find("<details>", at + 1)) ++folded;
  EXPECT_EQ(folded, (*lines_)[2]["objects"].size());
  EXPECT_NE(scene_dom.out.find("percas.ObjectIdentity"), std::string::npos);

  const fs::path shots = fs::path(test::BinaryDir()) / "docs-screenshots";
  fs::create_directories(shots);
  const json all = GetJson("/api/scenes");
  for (const auto& [name, hash] : std::vector<std::pair<std::string, std::string>>{
           {"browser-scenes.jpeg", ""},
           {"browser-scene.jpeg", "#/scene/" + all["scenes"][2]["id"].get<std::string>()},
           {"browser-objects.jpeg", "#/objects"},
           {"browser-object.jpeg", "#/object/" + *RunIdentities().begin()}}) {
    auto shot = flags;
    shot.insert(shot.end(), {"--screenshot=" + (shots / name).string(), base + hash});
    const auto r = test::RunProgram(test::FindOnPath("timeout"), shot);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const cv::Mat image = cv::imread((shots / name).string(), cv::IMREAD_COLOR);
    ASSERT_EQ(image.cols, 1280) << name;
    ASSERT_EQ(image.rows, 900) << name;
    // The header and query box are 9 % of the page: the view must add to them.
    cv::Mat diff;
    cv::absdiff(image, cv::Scalar(251, 251, 251), diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    EXPECT_GT(cv::countNonZero(diff), image.rows * image.cols * 15 / 100) << name << " shows nothing";
  }
}

}  // namespace
}  // namespace percas
