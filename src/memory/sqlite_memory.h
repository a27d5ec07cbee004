#pragma once

#include <mutex>
#include <string>

#include "percas/memory/perceptual_memory.h"

struct sqlite3;

namespace percas {

// The embedded store: one SQLite file in WAL mode, BSON scene and object
// documents in tables with indexed columns for time, frame, type and
// object identity (docs/memory.md). One transaction per scene.
class SqliteMemory final : public PerceptualMemory {
 public:
  // Read-only: the file must exist and be a percas memory; nothing is written.
  explicit SqliteMemory(const std::string& path, bool read_only = false);
  ~SqliteMemory() override;

  const std::string& uri() const noexcept override { return uri_; }
  void StoreEncoded(const EncodedDocument& document) override;
  std::vector<StoredScene> ListScenes(const SceneQuery& query) const override;
  std::vector<std::uint8_t> LoadSceneDocument(const std::string& id) const override;
  std::vector<std::vector<std::uint8_t>> LoadSceneLayers(const std::string& scene_id) const override;
  void PutObject(const StoredObject& object) override;
  void PutObjects(const std::vector<StoredObject>& objects) override;  // one transaction
  bool MergeObjectAttributes(const std::string& id, const std::vector<ObjectAttribute>& attributes) override;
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

 private:
  void Exec(const std::string& sql);
  void ExecWhileBusy(const std::string& sql);
  // Brings a version 1 or 2 file to this version, in one transaction.
  void Upgrade();
  void FillSummaries();  // object_summaries from version 3's tables
  void RequireJobs() const;

  std::string path_;
  std::string uri_;
  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
  bool has_summaries_ = true;        // false: a version 1 to 3 file opened read-only
  bool has_jobs_ = true;             // false: a version 1 or 2 file opened read-only
};

}  // namespace percas
