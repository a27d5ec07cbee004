#include "sqlite_memory.h"

#include <bson/bson.h>
#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <functional>
#include <thread>
#include <unordered_set>

#include "attribute_blob.h"
#include "bson_features.h"
#include "percas/error.h"

namespace percas {
namespace {

constexpr const char* kFormat = "percas.memory.sqlite";
// Version 2 added object_attributes (queries), 3 extents and jobs, 4
// object_summaries; older files are upgraded when opened for writing and
// read as they are otherwise.
constexpr int kSchemaVersion = 4;

constexpr const char* kSchema = R"sql(
CREATE TABLE percas_meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE scenes(
  id TEXT PRIMARY KEY,
  time_ns INTEGER NOT NULL,
  frame_index INTEGER NOT NULL,
  frame_id TEXT NOT NULL,
  source TEXT NOT NULL,
  pipeline TEXT NOT NULL,
  hypotheses INTEGER NOT NULL,
  doc BLOB NOT NULL);
CREATE INDEX scenes_by_time ON scenes(time_ns);
CREATE INDEX scenes_by_frame ON scenes(frame_index);
CREATE TABLE scene_types(scene_id TEXT NOT NULL, type TEXT NOT NULL, count INTEGER NOT NULL,
                         PRIMARY KEY(scene_id, type));
CREATE INDEX scene_types_by_type ON scene_types(type);
CREATE TABLE scene_layers(
  id TEXT PRIMARY KEY,
  scene_id TEXT NOT NULL REFERENCES scenes(id),
  stored_at_ns INTEGER NOT NULL,
  doc BLOB NOT NULL);
CREATE INDEX scene_layers_by_scene ON scene_layers(scene_id, stored_at_ns);
CREATE TABLE objects(
  id TEXT PRIMARY KEY,
  state TEXT NOT NULL,
  first_seen_ns INTEGER NOT NULL,
  last_seen_ns INTEGER NOT NULL,
  doc BLOB NOT NULL);
CREATE INDEX objects_by_last_seen ON objects(last_seen_ns);
CREATE INDEX objects_by_state ON objects(state);
)sql";

// The index queries use, and answer from without reading documents: one
// row per attribute value of each object with its provenance, and the
// object's last pose in its row (the document holds them too, and stays
// what export copies). The object's state is repeated in its rows so that
// a query's rarest evidence is read only for the states asked (a tenth of
// a long-lived memory is present), with its other evidences probed per
// candidate. Clustered by object (WITHOUT ROWID): an answer's values are
// one range of the table.
constexpr const char* kAttributeSchema = R"sql(
ALTER TABLE objects ADD COLUMN pose_frame TEXT NOT NULL DEFAULT '';
ALTER TABLE objects ADD COLUMN px REAL NOT NULL DEFAULT 0;
ALTER TABLE objects ADD COLUMN py REAL NOT NULL DEFAULT 0;
ALTER TABLE objects ADD COLUMN pz REAL NOT NULL DEFAULT 0;
ALTER TABLE objects ADD COLUMN qx REAL NOT NULL DEFAULT 0;
ALTER TABLE objects ADD COLUMN qy REAL NOT NULL DEFAULT 0;
ALTER TABLE objects ADD COLUMN qz REAL NOT NULL DEFAULT 0;
ALTER TABLE objects ADD COLUMN qw REAL NOT NULL DEFAULT 1;
CREATE TABLE object_attributes(
  object_id TEXT NOT NULL,
  seq INTEGER NOT NULL,
  state TEXT NOT NULL,
  key TEXT NOT NULL,
  value TEXT,
  number REAL,
  confidence REAL NOT NULL,
  annotator TEXT NOT NULL,
  frame_index INTEGER NOT NULL,
  frame_id TEXT NOT NULL,
  stamp_ns INTEGER NOT NULL,
  PRIMARY KEY(object_id, seq)) WITHOUT ROWID;
CREATE INDEX object_attributes_by_value ON object_attributes(key, value, state);
CREATE INDEX object_attributes_by_number ON object_attributes(key, state, number);
)sql";

// Version 3: the last pose's box sides, which spatial relations (on, left
// of) need (objects stored before have zeros: not known), and the job
// queue of asynchronous steps (docs/workers.md). A claim reads the
// claimable jobs of a state in priority order from jobs_claimable.
constexpr const char* kExtentSchema = R"sql(
ALTER TABLE objects ADD COLUMN ex REAL NOT NULL DEFAULT 0;
ALTER TABLE objects ADD COLUMN ey REAL NOT NULL DEFAULT 0;
ALTER TABLE objects ADD COLUMN ez REAL NOT NULL DEFAULT 0;
CREATE TABLE IF NOT EXISTS jobs(
  id TEXT PRIMARY KEY,
  pipeline TEXT NOT NULL,
  step TEXT NOT NULL,
  scene_id TEXT NOT NULL,
  object_id TEXT NOT NULL,
  priority INTEGER NOT NULL,
  state TEXT NOT NULL,
  lease_owner TEXT NOT NULL DEFAULT '',
  lease_expires_ns INTEGER NOT NULL DEFAULT 0,
  not_before_ns INTEGER NOT NULL DEFAULT 0,
  attempts INTEGER NOT NULL DEFAULT 0,
  failures INTEGER NOT NULL DEFAULT 0,
  last_error TEXT NOT NULL DEFAULT '',
  enqueued_ns INTEGER NOT NULL,
  started_ns INTEGER NOT NULL DEFAULT 0,
  finished_ns INTEGER NOT NULL DEFAULT 0);
CREATE INDEX IF NOT EXISTS jobs_claimable ON jobs(state, pipeline, priority DESC, enqueued_ns);
)sql";

// Version 4: what a query answers of an object, in one row per object
// under an integer key: its state, sightings, last pose and its attributes
// with their provenance (attribute_blob.h). An answer is one row read, not
// one per value and another for the pose, and the attribute rows carry the
// key so that the value indexes hand out integers in key order: two
// evidences' ranges are merged, and each answer is one rowid lookup
// (measured at 10⁶ objects, two evidences: most of the time went to text
// id lookups). object_attributes stays the index that finds candidates.
constexpr const char* kSummaryTables = R"sql(
CREATE TABLE object_summaries(
  key INTEGER PRIMARY KEY,
  id TEXT NOT NULL UNIQUE,
  state TEXT NOT NULL,
  first_seen_ns INTEGER NOT NULL,
  last_seen_ns INTEGER NOT NULL,
  pose_frame TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  ex REAL NOT NULL, ey REAL NOT NULL, ez REAL NOT NULL,
  attributes BLOB NOT NULL);
ALTER TABLE object_attributes ADD COLUMN object_key INTEGER NOT NULL DEFAULT 0;
DROP INDEX object_attributes_by_value;
DROP INDEX object_attributes_by_number;
)sql";
// Created once the keys are filled in (an upgrade fills them first).
constexpr const char* kSummaryIndexes = R"sql(
CREATE INDEX object_attributes_by_value ON object_attributes(key, value, state, object_key);
CREATE INDEX object_attributes_by_number ON object_attributes(key, state, number, object_key);
)sql";

// Lock upgrades and journal-mode changes can fail at once with BUSY (SQLite
// skips the busy handler where waiting could deadlock): `attempt` (an
// SQLite call, returning its result code) is made again while it reports
// BUSY or LOCKED, for as long as the busy timeout. Returns the last code.
template <class Attempt>
int RetryWhileBusy(Attempt attempt) {
  for (int tries = 0;; ++tries) {
    const int rc = attempt();
    if ((rc != SQLITE_BUSY && rc != SQLITE_LOCKED) || tries >= 500) return rc;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

class Statement {
 public:
  Statement(sqlite3* db, const char* sql, const std::string& file) : file_(file) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) {
      throw IoError(file + ": " + sqlite3_errmsg(db));
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& Bind(int i, std::int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Statement& Bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& Bind(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  Statement& BindNull(int i) {
    sqlite3_bind_null(stmt_, i);
    return *this;
  }
  // Ready to run again with new bindings.
  void Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  Statement& BindBlob(int i, const std::uint8_t* data, std::size_t size) {
    sqlite3_bind_blob64(stmt_, i, data, size, SQLITE_STATIC);
    return *this;
  }
  // True while rows come; throws IoError on failure.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw IoError(file_ + ": " + sqlite3_errmsg(sqlite3_db_handle(stmt_)));
  }
  // Step, waiting out another process's write lock beyond the busy
  // timeout's own waiting (a lock upgrade fails at once with BUSY).
  bool StepWhileBusy() {
    const int rc = RetryWhileBusy([&] {
      const int step = sqlite3_step(stmt_);
      if (step == SQLITE_BUSY || step == SQLITE_LOCKED) sqlite3_reset(stmt_);
      return step;
    });
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw IoError(file_ + ": " + sqlite3_errmsg(sqlite3_db_handle(stmt_)));
  }
  std::int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  double Real(int col) const { return sqlite3_column_double(stmt_, col); }
  bool IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  std::string Text(int col) const {
    const auto* t = sqlite3_column_text(stmt_, col);
    return t ? std::string(reinterpret_cast<const char*>(t), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
             : std::string();
  }
  // The column's bytes, valid until the next Step or Reset.
  std::pair<const std::uint8_t*, std::size_t> BlobView(int col) const {
    const auto* b = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
    return {b, b ? static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)) : 0};
  }
  std::vector<std::uint8_t> Blob(int col) const {
    const auto* b = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
    return b ? std::vector<std::uint8_t>(b, b + sqlite3_column_bytes(stmt_, col)) : std::vector<std::uint8_t>();
  }

 private:
  sqlite3_stmt* stmt_ = nullptr;
  std::string file_;
};

}  // namespace

SqliteMemory::SqliteMemory(const std::string& path, bool read_only)
    : path_(path), uri_("sqlite:" + std::filesystem::weakly_canonical(path).string()) {
  const bool existed = std::filesystem::exists(path);
  if (read_only && !existed) throw IoError(path + ": no such memory (reading a memory does not create one)");
  const int flags = (read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE) |
                    SQLITE_OPEN_FULLMUTEX;
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string message = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw IoError(path + ": cannot open the memory: " + message);
  }
  sqlite3_busy_timeout(db_, 5000);
  // With 64 kB pages SQLite's default cache is 31 pages: every query would
  // reread the index pages it just read. A 64 MB cache and reads mapped
  // from the file (no copy per page; up to SQLite's build limit, 2 GB on
  // Debian) keep a memory's indexes in memory for queries: mapping 256 MB
  // of a 10⁶-object memory's 2 GB gave 84 ms for two evidences, all of it 47.
  sqlite3_exec(db_, "PRAGMA cache_size = -65536; PRAGMA mmap_size = 8589934592", nullptr, nullptr, nullptr);
  try {
    // The first read tells a foreign or damaged file from ours.
    const auto list_tables = [&](bool& has_meta) {
      std::int64_t tables = 0;
      has_meta = false;
      Statement list(db_, "SELECT name FROM sqlite_master WHERE type = 'table'", path_);
      while (list.Step()) {
        ++tables;
        has_meta |= list.Text(0) == "percas_meta";
      }
      return tables;
    };
    bool has_meta = false;
    std::int64_t tables = list_tables(has_meta);
    if (tables > 0 && !has_meta) {
      throw IoError(path + ": a SQLite database, but not a percas memory (it has no percas_meta table); "
                           "refusing to change it");
    }
    if (tables == 0 && read_only) throw IoError(path + ": an empty file, not a percas memory");
    if (tables == 0) {
      // Scenes are megabytes of blobs: 64 kB pages write them in a sixteenth
      // of the page operations (measured: 41 → 13 ms CPU for a 10 MB scene).
      Exec("PRAGMA page_size = 65536");
      ExecWhileBusy("PRAGMA journal_mode = WAL");
      // Processes opening a new file at once (a run, its identity step, a
      // `percas memory` reader) serialise here; later ones find the tables.
      ExecWhileBusy("BEGIN IMMEDIATE");
      try {
        tables = list_tables(has_meta);
        if (tables == 0) {
          Exec(std::string(kSchema) + kAttributeSchema + kExtentSchema + kSummaryTables + kSummaryIndexes + "INSERT INTO percas_meta VALUES ('format', '" + kFormat +
               "'), ('schema_version', '" + std::to_string(kSchemaVersion) + "');");
          has_meta = true;
        }
        Exec("COMMIT");
      } catch (...) {
        sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
      }
    }
    {
      Statement meta(db_, "SELECT key, value FROM percas_meta", path_);
      std::map<std::string, std::string> values;
      while (meta.Step()) values[meta.Text(0)] = meta.Text(1);
      if (values["format"] != kFormat) {
        throw IoError(path + ": percas_meta.format is '" + values["format"] + "', not a percas memory");
      }
      const std::string& version = values["schema_version"];
      if ((version == "1" || version == "2" || version == "3") && !read_only) {
        Upgrade();
      } else if (version == "1" || version == "2" || version == "3") {
        has_summaries_ = false;  // queries scan the objects' documents instead
        has_jobs_ = version == "3";
      } else if (values["schema_version"] != std::to_string(kSchemaVersion)) {
        throw IoError(path + ": schema version " + values["schema_version"] + "; this percas reads version " +
                      std::to_string(kSchemaVersion));
      }
    }
    if (!read_only) {
      ExecWhileBusy("PRAGMA journal_mode = WAL");
      // WAL with synchronous NORMAL: a committed frame survives a crash of
      // the process (kill -9); only an OS crash or power loss can lose the
      // last commits, and never corrupts earlier ones.
      Exec("PRAGMA synchronous = NORMAL");
    }
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    if (!existed) std::filesystem::remove(path);
    throw;
  }
}

SqliteMemory::~SqliteMemory() {
  if (db_) sqlite3_close(db_);
}

void SqliteMemory::ExecWhileBusy(const std::string& sql) {
  const int rc = RetryWhileBusy([&] { return sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr); });
  if (rc != SQLITE_OK) throw IoError(path_ + ": " + sqlite3_errmsg(db_) + " (" + sql + ")");
}

void SqliteMemory::Exec(const std::string& sql) {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    std::string message = error ? error : sqlite3_errmsg(db_);
    sqlite3_free(error);
    throw IoError(path_ + ": " + message);
  }
}

void SqliteMemory::StoreEncoded(const EncodedDocument& d) {
  std::lock_guard lock(mutex_);
  if (d.kind == EncodedDocument::Kind::kLayer) {
    {
      Statement scene(db_, "SELECT 1 FROM scenes WHERE id = ?", path_);
      scene.Bind(1, d.scene_id);
      if (!scene.Step()) throw Error(uri_ + ": no scene " + d.scene_id + " to add a layer to");
    }
    Statement insert(db_, "INSERT INTO scene_layers(id, scene_id, stored_at_ns, doc) VALUES (?, ?, ?, ?)", path_);
    insert.Bind(1, d.id).Bind(2, d.scene_id).Bind(3, d.stored_at_ns).BindBlob(4, d.bson.data(), d.bson.size());
    insert.Step();
    return;
  }
  Exec("BEGIN IMMEDIATE");
  try {
    Statement insert(db_,
                     "INSERT INTO scenes(id, time_ns, frame_index, frame_id, source, pipeline, hypotheses, doc) "
                     "VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                     path_);
    insert.Bind(1, d.id)
        .Bind(2, d.time_ns)
        .Bind(3, static_cast<std::int64_t>(d.frame_index))
        .Bind(4, d.frame_id)
        .Bind(5, d.source)
        .Bind(6, d.pipeline)
        .Bind(7, d.hypotheses)
        .BindBlob(8, d.bson.data(), d.bson.size());
    insert.Step();
    for (const auto& [type, count] : d.types) {
      Statement row(db_, "INSERT INTO scene_types(scene_id, type, count) VALUES (?, ?, ?)", path_);
      row.Bind(1, d.id).Bind(2, type).Bind(3, count);
      row.Step();
    }
    Exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

std::vector<StoredScene> SqliteMemory::ListScenes(const SceneQuery& query) const {
  std::lock_guard lock(mutex_);
  Statement select(db_,
                   "SELECT id, time_ns, frame_index, frame_id, source, pipeline, hypotheses, length(doc) FROM scenes "
                   "WHERE time_ns BETWEEN ? AND ? ORDER BY time_ns, rowid LIMIT ?",
                   path_);
  select.Bind(1, query.from_ns).Bind(2, query.to_ns).Bind(3, query.limit ? static_cast<std::int64_t>(query.limit) : -1);
  std::vector<StoredScene> out;
  while (select.Step()) {
    StoredScene s;
    s.id = select.Text(0);
    s.time_ns = select.Int(1);
    s.frame_index = static_cast<std::uint64_t>(select.Int(2));
    s.frame_id = select.Text(3);
    s.source = select.Text(4);
    s.pipeline = select.Text(5);
    s.hypotheses = select.Int(6);
    s.bytes = select.Int(7);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::uint8_t> SqliteMemory::LoadSceneDocument(const std::string& id) const {
  std::lock_guard lock(mutex_);
  Statement select(db_, "SELECT doc FROM scenes WHERE id = ?", path_);
  select.Bind(1, id);
  if (!select.Step()) throw Error(uri_ + ": no scene " + id);
  return select.Blob(0);
}

std::vector<std::vector<std::uint8_t>> SqliteMemory::LoadSceneLayers(const std::string& scene_id) const {
  std::lock_guard lock(mutex_);
  Statement select(db_, "SELECT doc FROM scene_layers WHERE scene_id = ? ORDER BY stored_at_ns, rowid", path_);
  select.Bind(1, scene_id);
  std::vector<std::vector<std::uint8_t>> out;
  while (select.Step()) out.push_back(select.Blob(0));
  return out;
}

void SqliteMemory::PutObject(const StoredObject& object) { PutObjects({object}); }

namespace {

// Stores objects inside the caller's transaction: the document row with
// its pose columns, and the object's attribute rows in place of its old
// ones. The statements are prepared once for all the objects it writes.
class ObjectWriter {
 public:
  ObjectWriter(sqlite3* db, const std::string& file)
      : file_(file),
        upsert_(db,
                "INSERT INTO objects(id, state, first_seen_ns, last_seen_ns, doc, pose_frame, px, py, pz, qx, qy, qz, "
                "qw, ex, ey, ez) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT(id) DO UPDATE SET "
                "state = excluded.state, first_seen_ns = excluded.first_seen_ns, last_seen_ns = excluded.last_seen_ns, "
                "doc = excluded.doc, pose_frame = excluded.pose_frame, px = excluded.px, py = excluded.py, "
                "pz = excluded.pz, qx = excluded.qx, qy = excluded.qy, qz = excluded.qz, qw = excluded.qw, "
                "ex = excluded.ex, ey = excluded.ey, ez = excluded.ez",
                file),
        summary_(db,
                 "INSERT INTO object_summaries(id, state, first_seen_ns, last_seen_ns, pose_frame, px, py, pz, qx, qy, "
                 "qz, qw, ex, ey, ez, attributes) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT(id) "
                 "DO UPDATE SET state = excluded.state, first_seen_ns = excluded.first_seen_ns, last_seen_ns = "
                 "excluded.last_seen_ns, pose_frame = excluded.pose_frame, px = excluded.px, py = excluded.py, pz = "
                 "excluded.pz, qx = excluded.qx, qy = excluded.qy, qz = excluded.qz, qw = excluded.qw, ex = excluded.ex, "
                 "ey = excluded.ey, ez = excluded.ez, attributes = excluded.attributes RETURNING key",
                 file),
        clear_(db, "DELETE FROM object_attributes WHERE object_id = ?", file),
        remove_(db, "DELETE FROM objects WHERE id = ?", file),
        remove_summary_(db, "DELETE FROM object_summaries WHERE id = ?", file),
        insert_(db,
                "INSERT INTO object_attributes(object_id, seq, state, key, value, number, confidence, annotator, "
                "frame_index, frame_id, stamp_ns, object_key) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                file) {}

  // `document` is the object's encoded document (EncodeObjectDocument).
  void Write(const StoredObject& object, const std::vector<std::uint8_t>& document) {
    const auto& p = object.pose;
    upsert_.Reset();
    upsert_.Bind(1, object.id)
        .Bind(2, object.state)
        .Bind(3, object.first_seen_ns)
        .Bind(4, object.last_seen_ns)
        .BindBlob(5, document.data(), document.size())
        .Bind(6, p.frame);
    for (int k = 0; k < 3; ++k) upsert_.Bind(7 + k, p.position[k]);
    for (int k = 0; k < 4; ++k) upsert_.Bind(10 + k, p.orientation[k]);
    for (int k = 0; k < 3; ++k) upsert_.Bind(14 + k, p.extent[k]);
    upsert_.Step();
    // Identities found to be this object are stored under it alone now.
    for (const std::string& alias : object.aliases) {
      if (alias == object.id) continue;
      for (Statement* s : {&remove_, &remove_summary_, &clear_}) {
        s->Reset();
        s->Bind(1, alias);
        s->Step();
      }
    }
    const std::int64_t key = WriteSummary(object);
    clear_.Reset();
    clear_.Bind(1, object.id);
    clear_.Step();
    std::int64_t seq = 0;
    for (const ObjectAttribute& a : object.attributes) {
      insert_.Reset();
      insert_.Bind(1, object.id).Bind(2, seq++).Bind(3, object.state).Bind(4, a.key);
      insert_.Bind(7, static_cast<double>(a.confidence));
      insert_.Bind(8, a.annotator).Bind(9, a.frame_index).Bind(10, a.frame_id).Bind(11, a.stamp_ns).Bind(12, key);
      if (a.numeric()) {
        insert_.BindNull(5);
        if (std::isnan(a.number)) {
          insert_.BindNull(6);
        } else {
          insert_.Bind(6, a.number);
        }
      } else {
        insert_.Bind(5, a.value).BindNull(6);
      }
      insert_.Step();
    }
  }

  // The object's row in object_summaries, and its key (kept when the row
  // is rewritten). The upgrade to version 4 writes it alone, from what the
  // version 3 tables hold.
  std::int64_t WriteSummary(const StoredObject& object) {
    const auto& p = object.pose;
    const std::vector<std::uint8_t> blob = EncodeAttributeBlob(object.attributes);
    summary_.Reset();
    summary_.Bind(1, object.id).Bind(2, object.state).Bind(3, object.first_seen_ns).Bind(4, object.last_seen_ns);
    summary_.Bind(5, p.frame);
    for (int k = 0; k < 3; ++k) summary_.Bind(6 + k, p.position[k]);
    for (int k = 0; k < 4; ++k) summary_.Bind(9 + k, p.orientation[k]);
    for (int k = 0; k < 3; ++k) summary_.Bind(13 + k, p.extent[k]);
    summary_.BindBlob(16, blob.data(), blob.size());
    if (!summary_.Step()) throw IoError(file_ + ": no key for the summary of object '" + object.id + "'");
    const std::int64_t key = summary_.Int(0);
    while (summary_.Step()) {
    }
    return key;
  }

 private:
  std::string file_;
  Statement upsert_, summary_, clear_, remove_, remove_summary_, insert_;
};

}  // namespace

namespace {

// The stored object `id` (the caller holds the connection); a damaged
// document is an IoError naming the file and the object.
std::optional<StoredObject> ReadObject(sqlite3* db, const std::string& path, const std::string& id) {
  Statement select(db, "SELECT doc FROM objects WHERE id = ?", path);
  select.Bind(1, id);
  if (!select.Step()) return std::nullopt;
  const auto doc = select.Blob(0);
  try {
    return DecodeObjectDocument(doc.data(), doc.size());
  } catch (const TypeError& e) {
    throw IoError(path + ": stored object '" + id + "': " + e.what());
  }
}

// The object stored under `id`, or the one `id` was folded into (a late
// merge: it names `id` among its aliases). Only documents holding the
// name's bytes are decoded.
std::optional<StoredObject> ReadObjectOrAlias(sqlite3* db, const std::string& path, const std::string& id) {
  if (auto object = ReadObject(db, path, id)) return object;
  if (id.empty()) return std::nullopt;
  Statement select(db, "SELECT id, doc FROM objects WHERE instr(doc, ?) > 0", path);
  select.BindBlob(1, reinterpret_cast<const std::uint8_t*>(id.data()), id.size());
  while (select.Step()) {
    const std::string holder = select.Text(0);
    const auto doc = select.Blob(1);
    try {
      StoredObject object = DecodeObjectDocument(doc.data(), doc.size());
      if (std::find(object.aliases.begin(), object.aliases.end(), id) != object.aliases.end()) return object;
    } catch (const TypeError& e) {
      throw IoError(path + ": stored object '" + holder + "': " + e.what());
    }
  }
  return std::nullopt;
}

}  // namespace

void SqliteMemory::PutObjects(const std::vector<StoredObject>& objects) {
  // Encoded before the lock; an object merged with the stored one is
  // encoded inside it, once merged.
  std::vector<std::vector<std::uint8_t>> stored;
  for (const auto& object : objects) {
    stored.push_back(object.keep_other_attributes ? std::vector<std::uint8_t>() : EncodeObjectDocument(object));
  }
  std::lock_guard lock(mutex_);
  ExecWhileBusy("BEGIN IMMEDIATE");
  try {
    ObjectWriter writer(db_, path_);
    for (std::size_t k = 0; k < objects.size(); ++k) {
      if (!objects[k].keep_other_attributes) {
        writer.Write(objects[k], stored[k]);
        continue;
      }
      // Merged inside the transaction: no other writer comes in between.
      StoredObject merged = objects[k];
      if (const auto old = ReadObject(db_, path_, merged.id)) {
        merged.attributes = MergeAttributes(old->attributes, merged.attributes);
      }
      writer.Write(merged, EncodeObjectDocument(merged));
    }
    Exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

bool SqliteMemory::MergeObjectAttributes(const std::string& id, const std::vector<ObjectAttribute>& attributes) {
  std::lock_guard lock(mutex_);
  ExecWhileBusy("BEGIN IMMEDIATE");
  try {
    std::optional<StoredObject> object = ReadObjectOrAlias(db_, path_, id);
    if (object) {
      object->attributes = MergeAttributes(object->attributes, attributes);
      ObjectWriter writer(db_, path_);
      writer.Write(*object, EncodeObjectDocument(*object));
    }
    Exec("COMMIT");
    return object.has_value();
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

void SqliteMemory::Upgrade() {
  ExecWhileBusy("BEGIN IMMEDIATE");
  try {
    // Another process may have upgraded it meanwhile.
    std::string version;
    {
      Statement select(db_, "SELECT value FROM percas_meta WHERE key = 'schema_version'", path_);
      if (select.Step()) version = select.Text(0);
    }
    if (version == "1") {
      Exec(std::string(kAttributeSchema) + kExtentSchema + kSummaryTables + kSummaryIndexes);
      std::vector<std::vector<std::uint8_t>> docs;
      {
        Statement select(db_, "SELECT doc FROM objects", path_);
        while (select.Step()) docs.push_back(select.Blob(0));
      }
      // Each object stored again as it is, now with its pose and attribute rows.
      ObjectWriter writer(db_, path_);
      for (const auto& doc : docs) writer.Write(DecodeObjectDocument(doc.data(), doc.size()), doc);
    } else if (version == "2" || version == "3") {
      // Version 2's documents hold no extents either: its columns start as zeros.
      if (version == "2") Exec(kExtentSchema);
      Exec(kSummaryTables);
      FillSummaries();
      // A row of no object (none should exist) keeps key 0, which no summary has.
      Exec("UPDATE object_attributes SET object_key = coalesce((SELECT s.key FROM object_summaries s WHERE s.id = "
           "object_attributes.object_id), 0)");
      Exec(kSummaryIndexes);
    }
    Exec("UPDATE percas_meta SET value = '" + std::to_string(kSchemaVersion) + "' WHERE key = 'schema_version'");
    Exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

namespace {

// The object whose summary columns (state, sightings, pose and extent, from
// column `first`) a row holds, with the attributes of the blob in column
// `first + 15` when it has one.
StoredObject SummaryAt(const Statement& row, const std::string& path, int first = 0, bool blob = true) {
  StoredObject o;
  o.id = row.Text(first);
  o.state = row.Text(first + 1);
  o.first_seen_ns = row.Int(first + 2);
  o.last_seen_ns = row.Int(first + 3);
  o.pose.frame = row.Text(first + 4);
  o.pose.position = Eigen::Vector3d(row.Real(first + 5), row.Real(first + 6), row.Real(first + 7));
  o.pose.orientation = Eigen::Vector4d(row.Real(first + 8), row.Real(first + 9), row.Real(first + 10), row.Real(first + 11));
  o.pose.extent = Eigen::Vector3d(row.Real(first + 12), row.Real(first + 13), row.Real(first + 14));
  if (blob) {
    const auto [data, size] = row.BlobView(first + 15);
    DecodeAttributeBlob(data, size, path + ": stored object '" + o.id + "'", o.attributes);
  }
  return o;
}

}  // namespace

void SqliteMemory::FillSummaries() {
  // From the rows version 3 answered queries from, so that the answers stay
  // what they were.
  Statement select(db_,
                   "SELECT o.id, o.state, o.first_seen_ns, o.last_seen_ns, o.pose_frame, o.px, o.py, o.pz, o.qx, o.qy, "
                   "o.qz, o.qw, o.ex, o.ey, o.ez, v.key, v.value, v.number, v.confidence, v.annotator, v.frame_index, "
                   "v.frame_id, v.stamp_ns FROM objects o LEFT JOIN object_attributes v ON v.object_id = o.id "
                   "ORDER BY o.id, v.seq",
                   path_);
  ObjectWriter writer(db_, path_);
  std::optional<StoredObject> current;
  while (select.Step()) {
    if (!current || current->id != select.Text(0)) {
      if (current) writer.WriteSummary(*current);
      current = SummaryAt(select, path_, 0, false);
    }
    if (select.IsNull(15)) continue;
    ObjectAttribute a;
    a.key = select.Text(15);
    a.value = select.Text(16);
    a.number = select.IsNull(17) ? std::numeric_limits<double>::quiet_NaN() : select.Real(17);
    a.confidence = static_cast<float>(select.Real(18));
    a.annotator = select.Text(19);
    a.frame_index = select.Int(20);
    a.frame_id = select.Text(21);
    a.stamp_ns = select.Int(22);
    current->attributes.push_back(std::move(a));
  }
  if (current) writer.WriteSummary(*current);
}

std::vector<StoredObject> SqliteMemory::ListObjects() const {
  std::lock_guard lock(mutex_);
  Statement select(db_, "SELECT id, state, first_seen_ns, last_seen_ns, doc FROM objects ORDER BY first_seen_ns, id",
                   path_);
  std::vector<StoredObject> out;
  while (select.Step()) {
    const auto doc = select.Blob(4);
    // One damaged document must say which it is, not fail every command anonymously.
    try {
      out.push_back(DecodeObjectDocument(doc.data(), doc.size()));
    } catch (const TypeError& e) {
      throw IoError(path_ + ": stored object '" + select.Text(0) + "': " + e.what());
    }
  }
  return out;
}

std::optional<StoredObject> SqliteMemory::FindObject(const std::string& id) const {
  std::lock_guard lock(mutex_);
  return ReadObjectOrAlias(db_, path_, id);
}

ObjectQueryResult SqliteMemory::FindObjects(const ObjectQuery& query) const {
  if (!has_summaries_) return PerceptualMemory::FindObjects(query);
  std::lock_guard lock(mutex_);
  // The evidences the index answers; the rest are checked on the candidates.
  const std::vector<const AttributeConstraint*> indexed = IndexedEvidences(query);
  // Every state spelled out when any is asked: the indexes lead with it.
  const std::vector<std::string>& states = query.states.empty() ? ObjectStateNames() : query.states;
  std::string state_list;
  for (std::size_t k = 0; k < states.size(); ++k) state_list += k ? ", ?" : "?";
  // A driver's terms use the value indexes; a probe's (with_state false)
  // are marked with unary + so that SQLite looks the candidate's few rows
  // up by its object id instead of scanning the value index per candidate.
  const auto condition = [&](const AttributeConstraint& c, const std::string& t, bool with_state) {
    const std::string state = with_state ? " AND " + t + ".state IN (" + state_list + ")" : "";
    const std::string p = with_state ? "" : "+";
    if (!c.numeric()) return p + t + ".key = ? AND " + p + t + ".value = ?" + state;
    static const char* kOps[] = {"=", "<>", "<", "<=", ">", ">="};
    return p + t + ".key = ?" + state + " AND " + p + t + ".number " + kOps[static_cast<int>(c.op)] + " ?";
  };
  const auto bind = [&](Statement& st, int& i, const AttributeConstraint& c, bool with_state) {
    st.Bind(i++, c.key);
    if (!c.numeric()) st.Bind(i++, c.value);
    if (with_state) {
      for (const auto& state : states) st.Bind(i++, state);
    }
    if (c.numeric()) st.Bind(i++, c.number);
  };
  const std::string time_filter = "s.last_seen_ns >= ? AND s.last_seen_ns <= ?";
  // One row per answer: its summary (kSummaryTables; SummaryAt reads it).
  const std::string kColumns =
      "s.id, s.state, s.first_seen_ns, s.last_seen_ns, s.pose_frame, s.px, s.py, s.pz, s.qx, s.qy, s.qz, s.qw, s.ex, "
      "s.ey, s.ez, s.attributes";

  // Parameters in the order they appear in the statement.
  std::vector<std::function<void(Statement&, int&)>> binds;
  const auto bind_states = [&](Statement& st, int& i) {
    for (const auto& state : states) st.Bind(i++, state);
  };
  const auto bind_time = [&](Statement& st, int& i) {
    st.Bind(i++, query.seen_after_ns);
    st.Bind(i++, query.seen_before_ns);
  };
  std::string sql;
  std::int64_t expected_candidates = 0;  // at most; for reserving
  const bool scan = indexed.empty();
  // No evidence at all: the rank is by last sighting, then id, so a page of
  // it is a page of the objects table (the browser's listing of 10^4).
  const bool page = scan && query.where.empty() && query.limit > 0;
  if (page) {
    sql = "SELECT " + kColumns + " FROM (SELECT id FROM objects WHERE state IN (" + state_list +
          ") AND last_seen_ns >= ? AND last_seen_ns <= ? ORDER BY last_seen_ns DESC, id LIMIT ?) p CROSS JOIN "
          "object_summaries s WHERE s.id = p.id";
    binds.push_back(bind_states);
    binds.push_back(bind_time);
    binds.push_back([&](Statement& st, int& i) { st.Bind(i++, static_cast<std::int64_t>(query.limit + query.offset)); });
  } else if (scan) {
    // Nothing the index narrows: every object in the states and time asked.
    sql = "SELECT " + kColumns + " FROM object_summaries s WHERE s.state IN (" + state_list + ") AND " + time_filter;
    binds.push_back(bind_states);
    binds.push_back(bind_time);
  } else if (query.partial) {
    std::string any;
    for (std::size_t k = 0; k < indexed.size(); ++k) {
      any += (k ? " OR (" : "(") + condition(*indexed[k], "a", true) + ")";
      binds.push_back([&, c = indexed[k]](Statement& st, int& i) { bind(st, i, *c, true); });
    }
    sql = "SELECT " + kColumns + " FROM object_summaries s WHERE s.key IN (SELECT a.object_key FROM object_attributes "
          "a WHERE " + any + ") AND " + time_filter;
    binds.push_back(bind_time);
  } else {
    // The candidates are the intersection of the two rarest evidences'
    // index ranges, each read in key order and merged (measured at 10⁶
    // objects, two evidences: 3 ms, against 9 ms through a temporary B-tree
    // and 10 ms probing the rarer one's 14 000 candidates one by one). The
    // other evidences, and a second one far more common than the rarest,
    // are probed per candidate: few are left to probe, and reading a long
    // range would cost more.
    std::vector<std::pair<std::int64_t, const AttributeConstraint*>> counted;
    for (const auto* c : indexed) {
      Statement count(db_, ("SELECT count(*) FROM object_attributes a WHERE " + condition(*c, "a", true)).c_str(), path_);
      int i = 1;
      bind(count, i, *c, true);
      counted.push_back({count.Step() ? count.Int(0) : 0, c});
    }
    std::stable_sort(counted.begin(), counted.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    expected_candidates = counted[0].first;
    constexpr std::int64_t kIntersectUpTo = 8;  // times the rarest evidence's rows
    const auto intersected = [&](std::size_t k) {
      return k == 0 || (k == 1 && counted[1].first <= kIntersectUpTo * std::max<std::int64_t>(counted[0].first, 1));
    };
    std::string sets, probes;
    // The probes' parameters come after the time filter's.
    std::vector<std::function<void(Statement&, int&)>> probe_binds;
    for (std::size_t k = 0; k < counted.size(); ++k) {
      const auto* c = counted[k].second;
      const std::string t = "a" + std::to_string(k);
      if (intersected(k)) {
        sets += (k ? " INTERSECT " : "") + ("SELECT " + t + ".object_key FROM object_attributes " + t + " WHERE ") +
                condition(*c, t, true);
        binds.push_back([&, c](Statement& st, int& i) { bind(st, i, *c, true); });
        continue;
      }
      probe_binds.push_back([&, c](Statement& st, int& i) { bind(st, i, *c, false); });
      if (c->numeric()) {
        // A number's index is ordered by the number, not the object: the
        // probe reads the object's own rows instead.
        probes += " AND EXISTS (SELECT 1 FROM object_attributes " + t + " WHERE " + t + ".object_id = s.id AND " +
                  condition(*c, t, false) + ")";
      } else {
        // The value index's (key, value, state, object_key) prefix: every
        // probe of one query lands in the same small range of it.
        probes += " AND EXISTS (SELECT 1 FROM object_attributes " + t + " INDEXED BY object_attributes_by_value WHERE " +
                  t + ".key = ? AND " + t + ".value = ? AND " + t + ".state = s.state AND " + t + ".object_key = s.key)";
      }
    }
    // Ordered, the two ranges are merged instead of sorted into a B-tree.
    if (counted.size() > 1 && intersected(1)) sets += " ORDER BY 1";
    sql = "WITH ids(k) AS (" + sets + ") SELECT " + kColumns +
          " FROM ids CROSS JOIN object_summaries s WHERE s.key = ids.k AND " + time_filter + probes;
    binds.push_back(bind_time);
    binds.insert(binds.end(), probe_binds.begin(), probe_binds.end());
  }
  Statement select(db_, sql.c_str(), path_);
  int i = 1;
  for (const auto& b : binds) b(select, i);
  std::vector<StoredObject> candidates;
  candidates.reserve(static_cast<std::size_t>(std::clamp<std::int64_t>(expected_candidates, 16, 1 << 16)));
  // A driver holding two values of one object (a repeated colour, two
  // states asked) yields it twice: kept once.
  std::unordered_set<std::string> seen;
  while (select.Step()) {
    StoredObject o = SummaryAt(select, path_);
    if (seen.insert(o.id).second) candidates.push_back(std::move(o));
  }
  // The candidates through the reference matcher: the same answer and rank
  // as a scan, from only the objects the index found.
  return MatchObjects(std::move(candidates), query);
}

namespace {

constexpr const char* kJobColumns =
    "id, pipeline, step, scene_id, object_id, priority, state, lease_owner, lease_expires_ns, not_before_ns, "
    "attempts, failures, last_error, enqueued_ns, started_ns, finished_ns";

Job ReadJob(Statement& row) {
  Job j;
  j.id = row.Text(0);
  j.spec.pipeline = row.Text(1);
  j.spec.step = row.Text(2);
  j.spec.scene_id = row.Text(3);
  j.spec.object_id = row.Text(4);
  j.spec.priority = static_cast<int>(row.Int(5));
  if (const auto state = JobStateNamed(row.Text(6))) j.state = *state;
  j.lease_owner = row.Text(7);
  j.lease_expires_ns = row.Int(8);
  j.not_before_ns = row.Int(9);
  j.attempts = static_cast<int>(row.Int(10));
  j.failures = static_cast<int>(row.Int(11));
  j.last_error = row.Text(12);
  j.enqueued_ns = row.Int(13);
  j.started_ns = row.Int(14);
  j.finished_ns = row.Int(15);
  return j;
}

// An UPDATE of one job: true when it changed a row (the caller held it).
bool UpdateJob(sqlite3* db, const std::string& path, const std::string& sql, const std::function<void(Statement&)>& bind) {
  Statement update(db, sql.c_str(), path);
  bind(update);
  update.StepWhileBusy();
  return sqlite3_changes(db) > 0;
}

}  // namespace

void SqliteMemory::RequireJobs() const {
  if (!has_jobs_) throw ConfigError(path_ + ": a memory of an older percas, opened read-only, has no job queue");
}

bool SqliteMemory::EnqueueJob(const JobSpec& spec, std::int64_t now_ns) {
  RequireJobs();
  std::lock_guard lock(mutex_);
  Statement insert(db_,
                   "INSERT INTO jobs(id, pipeline, step, scene_id, object_id, priority, state, enqueued_ns) "
                   "VALUES (?, ?, ?, ?, ?, ?, 'queued', ?) ON CONFLICT(id) DO NOTHING",
                   path_);
  insert.Bind(1, JobId(spec)).Bind(2, spec.pipeline).Bind(3, spec.step).Bind(4, spec.scene_id);
  insert.Bind(5, spec.object_id).Bind(6, static_cast<std::int64_t>(spec.priority)).Bind(7, now_ns);
  insert.StepWhileBusy();
  return sqlite3_changes(db_) > 0;
}

std::optional<Job> SqliteMemory::ClaimJob(const std::string& worker, const std::vector<std::string>& pipelines,
                                          std::int64_t lease_ns, std::int64_t now_ns) {
  RequireJobs();
  if (pipelines.empty()) return std::nullopt;
  std::string in;
  for (std::size_t k = 0; k < pipelines.size(); ++k) in += k ? ", ?" : "?";
  // One statement: the row is chosen and leased under SQLite's write lock,
  // so two workers (threads or processes) never lease one job. A scene
  // another job holds is skipped: layers are built on the layers before
  // them, so two at once on one scene would number their annotations alike.
  const std::string sql =
      "UPDATE jobs SET state = 'leased', lease_owner = ?, lease_expires_ns = ?, attempts = attempts + 1, "
      "started_ns = ? WHERE id = (SELECT id FROM jobs WHERE pipeline IN (" + in +
      ") AND ((state = 'queued' AND not_before_ns <= ?) OR (state = 'leased' AND lease_expires_ns < ?)) "
      "AND scene_id NOT IN (SELECT scene_id FROM jobs WHERE state = 'leased' AND lease_expires_ns >= ?) "
      "ORDER BY priority DESC, enqueued_ns, id LIMIT 1) RETURNING " + kJobColumns;
  std::lock_guard lock(mutex_);
  Statement claim(db_, sql.c_str(), path_);
  claim.Bind(1, worker).Bind(2, now_ns + lease_ns).Bind(3, now_ns);
  int i = 4;
  for (const auto& p : pipelines) claim.Bind(i++, p);
  claim.Bind(i, now_ns).Bind(i + 1, now_ns).Bind(i + 2, now_ns);
  std::optional<Job> job;
  if (claim.StepWhileBusy()) job = ReadJob(claim);
  while (claim.Step()) {
  }
  return job;
}

bool SqliteMemory::RenewJob(const std::string& id, const std::string& worker, std::int64_t lease_ns,
                            std::int64_t now_ns) {
  RequireJobs();
  std::lock_guard lock(mutex_);
  return UpdateJob(db_, path_, "UPDATE jobs SET lease_expires_ns = ? WHERE id = ? AND state = 'leased' AND lease_owner = ?",
                      [&](Statement& s) { s.Bind(1, now_ns + lease_ns).Bind(2, id).Bind(3, worker); });
}

bool SqliteMemory::CompleteJob(const std::string& id, const std::string& worker, std::int64_t now_ns) {
  RequireJobs();
  std::lock_guard lock(mutex_);
  return UpdateJob(db_, path_,
      "UPDATE jobs SET state = 'done', finished_ns = ?, last_error = '' WHERE id = ? AND state = 'leased' AND "
      "lease_owner = ?",
      [&](Statement& s) { s.Bind(1, now_ns).Bind(2, id).Bind(3, worker); });
}

bool SqliteMemory::FailJob(const std::string& id, const std::string& worker, const std::string& error,
                           std::int64_t retry_after_ns, int max_failures, std::int64_t now_ns) {
  RequireJobs();
  std::lock_guard lock(mutex_);
  return UpdateJob(db_, path_,
      "UPDATE jobs SET failures = failures + 1, last_error = ?, lease_owner = '', "
      "state = CASE WHEN failures + 1 >= ? THEN 'quarantined' ELSE 'queued' END, "
      "finished_ns = CASE WHEN failures + 1 >= ? THEN ? ELSE 0 END, not_before_ns = ? "
      "WHERE id = ? AND state = 'leased' AND lease_owner = ?",
      [&](Statement& s) {
        s.Bind(1, error).Bind(2, static_cast<std::int64_t>(max_failures)).Bind(3, static_cast<std::int64_t>(max_failures));
        s.Bind(4, now_ns).Bind(5, now_ns + retry_after_ns).Bind(6, id).Bind(7, worker);
      });
}

bool SqliteMemory::ReleaseJob(const std::string& id, const std::string& worker) {
  RequireJobs();
  std::lock_guard lock(mutex_);
  return UpdateJob(db_, path_,
      "UPDATE jobs SET state = 'queued', lease_owner = '', attempts = max(attempts - 1, 0) WHERE id = ? AND "
      "state = 'leased' AND lease_owner = ?",
      [&](Statement& s) { s.Bind(1, id).Bind(2, worker); });
}

std::vector<Job> SqliteMemory::ListJobs(std::optional<JobState> state) const {
  RequireJobs();
  std::lock_guard lock(mutex_);
  Statement select(db_,
                   (std::string("SELECT ") + kJobColumns + " FROM jobs" + (state ? " WHERE state = ?" : "") +
                    " ORDER BY enqueued_ns, id")
                       .c_str(),
                   path_);
  if (state) select.Bind(1, std::string(EnumName(*state)));
  std::vector<Job> out;
  while (select.Step()) out.push_back(ReadJob(select));
  return out;
}

std::optional<Job> SqliteMemory::FindJob(const std::string& id) const {
  RequireJobs();
  std::lock_guard lock(mutex_);
  Statement select(db_, (std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?").c_str(), path_);
  select.Bind(1, id);
  if (!select.Step()) return std::nullopt;
  return ReadJob(select);
}

std::int64_t SqliteMemory::RetryQuarantinedJobs(std::int64_t now_ns) {
  RequireJobs();
  std::lock_guard lock(mutex_);
  Statement update(db_,
                   "UPDATE jobs SET state = 'queued', failures = 0, not_before_ns = ?, finished_ns = 0 WHERE state = "
                   "'quarantined'",
                   path_);
  update.Bind(1, now_ns);
  update.StepWhileBusy();
  return sqlite3_changes(db_);
}

std::int64_t SqliteMemory::PurgeDoneJobs() {
  RequireJobs();
  std::lock_guard lock(mutex_);
  Statement remove(db_, "DELETE FROM jobs WHERE state = 'done'", path_);
  remove.StepWhileBusy();
  return sqlite3_changes(db_);
}

MemoryStats SqliteMemory::Stats() const {
  std::lock_guard lock(mutex_);
  MemoryStats stats;
  Statement scenes(db_, "SELECT count(*), coalesce(sum(length(doc)), 0), coalesce(min(time_ns), 0), "
                        "coalesce(max(time_ns), 0) FROM scenes", path_);
  if (scenes.Step()) {
    stats.scenes = scenes.Int(0);
    stats.scene_bytes = scenes.Int(1);
    stats.first_ns = scenes.Int(2);
    stats.last_ns = scenes.Int(3);
  }
  Statement objects(db_, "SELECT count(*) FROM objects", path_);
  if (objects.Step()) stats.objects = objects.Int(0);
  return stats;
}

void SqliteMemory::ForEachDocument(const std::string& collection,
                                   const std::function<void(const std::uint8_t*, std::size_t)>& visit) const {
  const char* sql = collection == "scenes"         ? "SELECT doc FROM scenes ORDER BY time_ns, rowid"
                    : collection == "scene_layers" ? "SELECT doc FROM scene_layers ORDER BY stored_at_ns, rowid"
                    : collection == "objects"      ? "SELECT doc FROM objects ORDER BY first_seen_ns, id"
                                                   : nullptr;
  if (!sql) throw ConfigError("collection '" + collection + "': expected scenes, scene_layers or objects");
  std::lock_guard lock(mutex_);
  Statement select(db_, sql, path_);
  while (select.Step()) {
    const auto doc = select.Blob(0);
    visit(doc.data(), doc.size());
  }
}

}  // namespace percas
