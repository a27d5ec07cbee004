// percas serve: the memory browser over HTTP (cpp-httplib).
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>

#include "commands.h"
#include "memory_browser.h"
#include "percas/error.h"
// After Eigen (through the percas headers): a resolver header httplib pulls
// in (resolv.h) defines `_res`, a parameter name in Eigen templates seen after it.
#include <httplib.h>

namespace percas::cli {
namespace {

std::atomic<bool> g_stop_serving{false};

// Only the flag is touched in the handler; a watcher thread stops the server.
extern "C" void OnServeStop(int) { g_stop_serving.store(true); }

MemoryBrowser::Params ParamsOf(const httplib::Request& request) {
  return MemoryBrowser::Params(request.params.begin(), request.params.end());
}

void Send(httplib::Response& response, BrowserReply reply) {
  response.status = reply.status;
  if (reply.body.size() <= (1u << 20)) {
    response.set_content(std::move(reply.body), reply.content_type.c_str());
    return;
  }
  // A large scene goes out in pieces, without a second copy in the response.
  auto body = std::make_shared<std::string>(std::move(reply.body));
  response.set_content_provider(body->size(), reply.content_type.c_str(),
                                [body](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                                  const std::size_t n = std::min<std::size_t>(length, 256 * 1024);
                                  return sink.write(body->data() + offset, n);
                                });
}

bool IsLoopback(const std::string& address) {
  return address == "127.0.0.1" || address == "localhost" || address == "::1" || address.rfind("127.", 0) == 0;
}

}  // namespace

int Serve(const Registry& registry, const ServeArguments& args) {
  // Read-only: the browser never creates or changes a memory.
  const auto memory = OpenMemory(args.memory, MemoryAccess::kReadOnly);
  std::optional<SemanticMap> map;
  if (!args.map.empty()) map = LoadSemanticMap(args.map);
  const MemoryBrowser browser(*memory, registry, std::move(map));

  httplib::Server server;
  server.new_task_queue = [threads = args.threads] { return new httplib::ThreadPool(static_cast<std::size_t>(threads)); };
  for (const auto& asset : WebAssets()) {
    server.Get(asset.path, [asset](const httplib::Request&, httplib::Response& response) {
      response.set_content(reinterpret_cast<const char*>(asset.data), asset.size, asset.content_type);
      response.set_header("Cache-Control", "no-cache");
    });
  }
  server.Get("/api/memory", [&](const httplib::Request&, httplib::Response& r) { Send(r, browser.Summary()); });
  server.Get("/api/scenes", [&](const httplib::Request& q, httplib::Response& r) { Send(r, browser.Scenes(ParamsOf(q))); });
  server.Get(R"(/api/scenes/([^/]+))", [&](const httplib::Request& q, httplib::Response& r) {
    Send(r, browser.Scene(q.matches[1]));
  });
  server.Get(R"(/api/scenes/([^/]+)/image\.png)", [&](const httplib::Request& q, httplib::Response& r) {
    Send(r, browser.SceneImage(q.matches[1], ParamsOf(q)));
  });
  server.Get("/api/objects", [&](const httplib::Request& q, httplib::Response& r) { Send(r, browser.Objects(ParamsOf(q))); });
  server.Get(R"(/api/objects/([^/]+))", [&](const httplib::Request& q, httplib::Response& r) {
    Send(r, browser.Object(q.matches[1], ParamsOf(q)));
  });
  server.Post("/api/query", [&](const httplib::Request& q, httplib::Response& r) { Send(r, browser.Query(q.body)); });
  // Anything else under /api is a JSON 404; a write method is refused.
  server.set_error_handler([](const httplib::Request& q, httplib::Response& r) {
    if (r.status == 404 && r.body.empty()) {
      r.set_content("{\"error\":\"no such resource: " + q.method + " " + q.path + "\"}", "application/json");
    }
  });
  for (const char* method : {"PUT", "DELETE", "PATCH"}) {
    auto refuse = [method](const httplib::Request&, httplib::Response& r) {
      r.status = 405;
      r.set_content(std::string("{\"error\":\"") + method + " is not allowed: the memory browser is read-only\"}",
                    "application/json");
    };
    if (std::string(method) == "PUT") server.Put(".*", refuse);
    if (std::string(method) == "DELETE") server.Delete(".*", refuse);
    if (std::string(method) == "PATCH") server.Patch(".*", refuse);
  }
  server.set_exception_handler([](const httplib::Request&, httplib::Response& r, std::exception_ptr e) {
    std::string message = "internal error";
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& x) {
      message = x.what();
    } catch (...) {
    }
    r.status = 500;
    r.set_content(nlohmann::json({{"error", message}}).dump(), "application/json");
  });
  server.set_payload_max_length(1 << 20);  // queries are small
  // A browser keeps up to six connections open, each holding a thread of
  // the pool while idle: short keep-alive so that no request waits for one.
  server.set_keep_alive_timeout(1);

  if (!IsLoopback(args.bind)) {
    std::fprintf(stderr, "percas: warning: serving on %s: anyone who can reach it can read the memory\n", args.bind.c_str());
  }
  int port = args.port;
  if (port == 0) {
    port = server.bind_to_any_port(args.bind.c_str());
  } else if (!server.bind_to_port(args.bind.c_str(), port)) {
    port = -1;
  }
  if (port < 0) throw IoError("serve: cannot listen on " + args.bind + ":" + std::to_string(args.port));
  g_stop_serving.store(false);
  std::signal(SIGTERM, OnServeStop);
  std::signal(SIGINT, OnServeStop);
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    while (!done.load()) {
      if (g_stop_serving.load()) {
        server.stop();
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  std::fprintf(stderr, "percas: serving %s at http://%s:%d/\n", memory->uri().c_str(), args.bind.c_str(), port);
  std::fflush(stderr);
  const bool ok = server.listen_after_bind();
  done.store(true);
  watcher.join();
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGINT, SIG_DFL);
  if (!ok) throw IoError("serve: the server stopped with an error");
  std::fprintf(stderr, "percas: stopped\n");
  return kExitOk;
}

}  // namespace percas::cli
