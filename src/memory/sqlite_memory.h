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
  std::vector<StoredObject> ListObjects() const override;
  std::optional<StoredObject> FindObject(const std::string& id) const override;
  ObjectQueryResult FindObjects(const ObjectQuery& query) const override;
  MemoryStats Stats() const override;
  void ForEachDocument(const std::string& collection,
                       const std::function<void(const std::uint8_t*, std::size_t)>& visit) const override;

 private:
  void Exec(const std::string& sql);
  void ExecWhileBusy(const std::string& sql);
  // Brings a version 1 or 2 file to this version, in one transaction.
  void Upgrade();

  std::string path_;
  std::string uri_;
  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
  bool has_attribute_index_ = true;  // false: a version 1 file opened read-only
  bool has_extent_columns_ = true;   // false: a version 2 file opened read-only
};

}  // namespace percas
