#pragma once

#include <string>

#include "percas/memory/perceptual_memory.h"

#include <bson/bson.h>

struct _mongoc_client_pool_t;
struct _mongoc_client_t;

namespace percas {

// The fleet store: a MongoDB database (libmongoc) with collections
// scenes, scene_layers and objects, indexes created at start, writes
// acknowledged with write concern majority/journaled (docs/memory.md).
class MongoMemory final : public PerceptualMemory {
 public:
  // Throws ConfigError for a malformed URI, IoError when the server does
  // not answer within the server selection timeout (3 s unless the URI
  // sets serverSelectionTimeoutMS).
  // Read-only: the database must hold a percas memory; no indexes are created.
  explicit MongoMemory(const std::string& uri, bool read_only = false);
  ~MongoMemory() override;

  const std::string& uri() const noexcept override { return uri_text_; }
  void StoreEncoded(const EncodedDocument& document) override;
  std::vector<StoredScene> ListScenes(const SceneQuery& query) const override;
  std::vector<std::uint8_t> LoadSceneDocument(const std::string& id) const override;
  std::vector<std::vector<std::uint8_t>> LoadSceneLayers(const std::string& scene_id) const override;
  void PutObject(const StoredObject& object) override;
  std::vector<StoredObject> ListObjects() const override;
  std::optional<StoredObject> FindObject(const std::string& id) const override;
  ObjectQueryResult FindObjects(const ObjectQuery& query) const override;
  MemoryStats Stats() const override;
  void ForEachDocument(const std::string& collection,
                       const std::function<void(const std::uint8_t*, std::size_t)>& visit) const override;
  bool EnqueueJob(const JobSpec& spec, std::int64_t now_ns) override;
  std::optional<Job> ClaimJob(const std::string& worker, const std::vector<std::string>& pipelines,
                              std::int64_t lease_ns, std::int64_t now_ns) override;
  bool RenewJob(const std::string& id, const std::string& worker, std::int64_t lease_ns, std::int64_t now_ns) override;
  bool CompleteJob(const std::string& id, const std::string& worker, std::int64_t now_ns) override;
  bool FailJob(const std::string& id, const std::string& worker, const std::string& error, std::int64_t retry_after_ns,
               int max_failures, std::int64_t now_ns) override;
  bool ReleaseJob(const std::string& id, const std::string& worker) override;
  std::vector<Job> ListJobs(std::optional<JobState> state) const override;
  std::optional<Job> FindJob(const std::string& id) const override;
  std::int64_t RetryQuarantinedJobs(std::int64_t now_ns) override;
  std::int64_t PurgeDoneJobs() override;
  std::unique_ptr<JobWakeup> WatchJobs() const override;

 private:
  std::vector<StoredObject> FindDecoded(const bson_t* filter) const;  // decoded, in first-seen order
  void CreateIndexes();
  void RequireExistingMemory(_mongoc_client_t* client) const;
  void Insert(const char* collection, const std::uint8_t* data, std::size_t size);
  void LoadSceneSummaryOrThrow(const std::string& id) const;
  void InsertThroughGridFs(_mongoc_client_t* client, const bson_t& doc);
  std::vector<std::uint8_t> DownloadFromGridFs(_mongoc_client_t* client, const bson_t& reference) const;
  static bool IsGridFsReference(const bson_t& doc);
  std::int64_t UpdateJobs(const bson_t* filter, const bson_t* update, bool many, const std::string& what) const;
  std::optional<Job> ModifyJob(const bson_t* query, const bson_t* sort, const bson_t* update,
                               const std::string& what) const;

  std::string uri_text_;  // credentials redacted: what messages and uri() show
  std::string database_;
  _mongoc_client_pool_t* pool_ = nullptr;
};

}  // namespace percas
