#include "mongo_memory.h"

#include <mongoc/mongoc.h>

#include <chrono>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>

#include "bson_features.h"
#include "percas/error.h"

namespace percas {
namespace {

using bson_detail::OwnedBson;

// MongoDB's document limit, less room for the insert command around it.
constexpr std::size_t kMaxDocumentBytes = 16 * 1024 * 1024 - 16 * 1024;

// libmongoc is initialised once per process, and never cleaned up: other
// code in the process (a robot executive) may use it too.
// The driver's own log: warnings and errors reach the user (prefixed, with
// any credentials in them redacted); its info and debug chatter (a dead
// server's monitor retries every half second) does not.
void LogToUser(mongoc_log_level_t level, const char* domain, const char* message, void*) {
  if (level > MONGOC_LOG_LEVEL_WARNING) return;
  std::fprintf(stderr, "percas: mongodb %s: %s\n", domain ? domain : "driver", RedactUri(message ? message : "").c_str());
}

void InitMongoc() {
  static const bool done = [] {
    mongoc_init();
    mongoc_log_set_handler(&LogToUser, nullptr);
    return true;
  }();
  (void)done;
}

// A client borrowed from the pool for one operation.
class PooledClient {
 public:
  explicit PooledClient(mongoc_client_pool_t* pool) : pool_(pool), client_(mongoc_client_pool_pop(pool)) {}
  ~PooledClient() { mongoc_client_pool_push(pool_, client_); }
  PooledClient(const PooledClient&) = delete;
  PooledClient& operator=(const PooledClient&) = delete;
  mongoc_client_t* get() const noexcept { return client_; }

 private:
  mongoc_client_pool_t* pool_;
  mongoc_client_t* client_;
};

class Collection {
 public:
  Collection(mongoc_client_t* client, const std::string& db, const char* name)
      : collection_(mongoc_client_get_collection(client, db.c_str(), name)) {}
  ~Collection() { mongoc_collection_destroy(collection_); }
  Collection(const Collection&) = delete;
  Collection& operator=(const Collection&) = delete;
  mongoc_collection_t* get() const noexcept { return collection_; }

 private:
  mongoc_collection_t* collection_;
};

class Cursor {
 public:
  explicit Cursor(mongoc_cursor_t* cursor) : cursor_(cursor) {}
  ~Cursor() { mongoc_cursor_destroy(cursor_); }
  Cursor(const Cursor&) = delete;
  Cursor& operator=(const Cursor&) = delete;
  // False at the end; throws IoError when the cursor failed.
  bool Next(const bson_t** doc, const std::string& what) {
    if (mongoc_cursor_next(cursor_, doc)) return true;
    bson_error_t error;
    if (mongoc_cursor_error(cursor_, &error)) throw IoError(what + ": " + error.message);
    return false;
  }

 private:
  mongoc_cursor_t* cursor_;
};

std::vector<std::uint8_t> BytesOf(const bson_t* doc) {
  const std::uint8_t* data = bson_get_data(doc);
  return std::vector<std::uint8_t>(data, data + doc->len);
}

}  // namespace

MongoMemory::MongoMemory(const std::string& uri_text, bool read_only) : uri_text_(RedactUri(uri_text)) {
  InitMongoc();
  bson_error_t error;
  mongoc_uri_t* uri = mongoc_uri_new_with_error(uri_text.c_str(), &error);
  if (!uri) throw ConfigError("memory '" + uri_text_ + "': " + RedactUri(error.message));
  // Fail in seconds, not the driver's default 30 s, when the server is down.
  if (!mongoc_uri_has_option(uri, MONGOC_URI_SERVERSELECTIONTIMEOUTMS)) {
    mongoc_uri_set_option_as_int32(uri, MONGOC_URI_SERVERSELECTIONTIMEOUTMS, 3000);
  }
  // A server that hangs must not hold a write for the driver's default 5 minutes.
  if (!mongoc_uri_has_option(uri, MONGOC_URI_SOCKETTIMEOUTMS)) {
    mongoc_uri_set_option_as_int32(uri, MONGOC_URI_SOCKETTIMEOUTMS, 10000);
  }
  const char* db = mongoc_uri_get_database(uri);
  database_ = db && *db ? db : "percas";
  pool_ = mongoc_client_pool_new(uri);
  mongoc_uri_destroy(uri);
  if (!pool_) throw ConfigError("memory '" + uri_text_ + "': the driver rejected the URI");
  mongoc_client_pool_set_error_api(pool_, MONGOC_ERROR_API_VERSION_2);
  mongoc_client_pool_set_appname(pool_, "percas");
  try {
    PooledClient client(pool_);
    OwnedBson ping, reply;
    BSON_APPEND_INT32(ping.get(), "ping", 1);
    if (!mongoc_client_command_simple(client.get(), "admin", ping.get(), nullptr, reply.get(), &error)) {
      throw IoError(uri_text_ + ": the MongoDB server does not answer: " + RedactUri(error.message));
    }
    if (read_only) {
      RequireExistingMemory(client.get());
    } else {
      CreateIndexes();
    }
  } catch (...) {
    mongoc_client_pool_destroy(pool_);
    pool_ = nullptr;
    throw;
  }
}

MongoMemory::~MongoMemory() {
  if (pool_) mongoc_client_pool_destroy(pool_);
}

void MongoMemory::RequireExistingMemory(mongoc_client_t* client) const {
  mongoc_database_t* db = mongoc_client_get_database(client, database_.c_str());
  bson_error_t error{};
  bool found = false;
  for (const char* name : {"scenes", "objects"}) {
    found = found || mongoc_database_has_collection(db, name, &error);
    if (error.code != 0) break;
  }
  mongoc_database_destroy(db);
  if (error.code != 0) throw IoError(uri_text_ + ": listing the collections failed: " + error.message);
  if (!found) {
    throw IoError(uri_text_ + ": database '" + database_ +
                  "' holds no percas memory (no scenes or objects; reading a memory does not create one)");
  }
}

void MongoMemory::CreateIndexes() {
  // {collection: [(name, {key: order, ...}), ...]}; what ListScenes, replay
  // and identity resolution query by.
  struct Index {
    const char* collection;
    const char* name;
    std::vector<std::pair<const char*, int>> keys;
  };
  const Index indexes[] = {
      {"scenes", "by_time", {{"frame.stamp", 1}}},
      {"scenes", "by_frame", {{"frame.index", 1}}},
      {"scenes", "by_type", {{"hypotheses.annotations.type", 1}}},
      {"scene_layers", "by_scene", {{"scene_id", 1}, {"stored_at", 1}}},
      {"objects", "by_identity", {{"identity", 1}}},
      {"objects", "by_last_seen", {{"last_seen", 1}}},
      {"objects", "by_state", {{"state", 1}}},
      // detect (FindObjects): an evidence's key and value (or number), then the state.
      {"objects", "by_attribute", {{"attributes.key", 1}, {"attributes.value", 1}, {"state", 1}}},
      {"objects", "by_attribute_number", {{"attributes.key", 1}, {"attributes.number", 1}}},
      // The job queue: claims by state, pipeline and rank; live leases by scene.
      {"jobs", "claimable", {{"state", 1}, {"pipeline", 1}, {"priority", -1}, {"enqueued_ns", 1}}},
      {"jobs", "by_scene", {{"scene_id", 1}, {"state", 1}}},
  };
  PooledClient client(pool_);
  for (const auto& index : indexes) {
    Collection collection(client.get(), database_, index.collection);
    OwnedBson command, reply;
    bson_t list, entry, keys;
    BSON_APPEND_UTF8(command.get(), "createIndexes", index.collection);
    bson_append_array_begin(command.get(), "indexes", -1, &list);
    bson_append_document_begin(&list, "0", -1, &entry);
    bson_append_document_begin(&entry, "key", -1, &keys);
    for (const auto& [field, order] : index.keys) BSON_APPEND_INT32(&keys, field, order);
    bson_append_document_end(&entry, &keys);
    BSON_APPEND_UTF8(&entry, "name", index.name);
    bson_append_document_end(&list, &entry);
    bson_append_array_end(command.get(), &list);
    bson_error_t error;
    if (!mongoc_collection_write_command_with_opts(collection.get(), command.get(), nullptr, reply.get(), &error)) {
      throw IoError(uri_text_ + ": cannot create index " + index.collection + "." + index.name + ": " + error.message);
    }
  }
}

void MongoMemory::Insert(const char* collection_name, const std::uint8_t* data, std::size_t size) {
  bson_t doc;
  bson_detail::InitStaticChecked(&doc, data, size, std::string(collection_name) + " document");
  PooledClient client(pool_);
  if (size > kMaxDocumentBytes) {
    if (std::string(collection_name) != "scenes") {
      throw IoError(uri_text_ + ": a " + std::to_string(size / 1000000) + " MB " + collection_name +
                    " document exceeds MongoDB's 16 MB limit");
    }
    InsertThroughGridFs(client.get(), doc);
    return;
  }
  Collection collection(client.get(), database_, collection_name);
  bson_error_t error;
  // Majority write concern: acknowledged means it survives the primary's loss.
  OwnedBson opts;
  bson_t wc;
  bson_append_document_begin(opts.get(), "writeConcern", -1, &wc);
  BSON_APPEND_UTF8(&wc, "w", "majority");
  BSON_APPEND_BOOL(&wc, "j", true);
  bson_append_document_end(opts.get(), &wc);
  if (!mongoc_collection_insert_one(collection.get(), &doc, opts.get(), nullptr, &error)) {
    // A retry after a lost acknowledgement finds its own earlier insert.
    if (error.code == 11000) return;
    throw IoError(uri_text_ + ": insert into " + collection_name + " failed: " + error.message);
  }
}

// A scene over MongoDB's 16 MB document limit (an HD cloud): the document
// goes to the GridFS bucket "scene_documents" under the scene's id, and the
// scenes collection gets a reference with what listing and queries need.
void MongoMemory::InsertThroughGridFs(mongoc_client_t* client, const bson_t& doc) {
  bson_iter_t root;
  bson_iter_init(&root, &doc);
  if (!bson_iter_find(&root, "_id") || !BSON_ITER_HOLDS_OID(&root)) {
    throw TypeError("a scene for GridFS needs an ObjectId _id");
  }
  const bson_value_t* id = bson_iter_value(&root);
  mongoc_database_t* db = mongoc_client_get_database(client, database_.c_str());
  OwnedBson bucket_opts;
  BSON_APPEND_UTF8(bucket_opts.get(), "bucketName", "scene_documents");
  bson_error_t error;
  mongoc_gridfs_bucket_t* bucket = mongoc_gridfs_bucket_new(db, bucket_opts.get(), nullptr, &error);
  if (!bucket) {
    mongoc_database_destroy(db);
    throw IoError(uri_text_ + ": GridFS: " + error.message);
  }
  const std::string hex = bson_detail::ObjectIdHex(id->value.v_oid);
  mongoc_stream_t* stream =
      mongoc_gridfs_bucket_open_upload_stream_with_id(bucket, id, hex.c_str(), nullptr, &error);
  bool ok = stream != nullptr;
  if (ok) {
    ok = mongoc_stream_write(stream, const_cast<std::uint8_t*>(bson_get_data(&doc)), doc.len, 0) ==
         static_cast<ssize_t>(doc.len);
    if (!ok) mongoc_gridfs_bucket_stream_error(stream, &error);
    mongoc_stream_close(stream);
    if (ok && mongoc_gridfs_bucket_stream_error(stream, &error)) ok = false;
    mongoc_stream_destroy(stream);
  }
  mongoc_gridfs_bucket_destroy(bucket);
  mongoc_database_destroy(db);
  if (!ok) throw IoError(uri_text_ + ": GridFS upload of scene " + hex + " failed: " + error.message);

  // The reference: the scene's small top-level fields, without views and
  // with hypotheses reduced to their count.
  OwnedBson reference;
  bson_iter_init(&root, &doc);
  while (bson_iter_next(&root)) {
    const std::string key = bson_iter_key(&root);
    if (key == "views" || key == "annotations" || key == "hypotheses") continue;
    if (key == "format") {
      BSON_APPEND_UTF8(reference.get(), "format", "percas.scene_ref");
      continue;
    }
    bson_append_iter(reference.get(), key.c_str(), -1, &root);
  }
  std::int32_t hypotheses = 0;
  bson_iter_init(&root, &doc);
  if (bson_iter_find(&root, "hypotheses") && BSON_ITER_HOLDS_ARRAY(&root)) {
    bson_iter_t it;
    bson_iter_recurse(&root, &it);
    while (bson_iter_next(&it)) ++hypotheses;
  }
  BSON_APPEND_INT32(reference.get(), "hypothesis_count", hypotheses);
  BSON_APPEND_INT64(reference.get(), "document_bytes", doc.len);
  BSON_APPEND_UTF8(reference.get(), "gridfs_bucket", "scene_documents");
  Collection scenes(client, database_, "scenes");
  if (!mongoc_collection_insert_one(scenes.get(), reference.get(), nullptr, nullptr, &error) && error.code != 11000) {
    throw IoError(uri_text_ + ": insert into scenes failed: " + error.message);
  }
}

// Reads the GridFS chunks in order with small batches: a reply batch of
// 255 kB chunks must stay under the wire limit on any server.
std::vector<std::uint8_t> MongoMemory::DownloadFromGridFs(mongoc_client_t* client, const bson_t& reference) const {
  bson_iter_t root;
  bson_iter_init(&root, &reference);
  if (!bson_iter_find(&root, "_id") || !BSON_ITER_HOLDS_OID(&root)) throw TypeError("scene reference without _id");
  const bson_oid_t oid = *bson_iter_oid(&root);
  const std::string hex = bson_detail::ObjectIdHex(oid);
  std::int64_t expected = -1;
  if (bson_iter_init_find(&root, &reference, "document_bytes")) expected = bson_detail::ReadInteger(root, "document_bytes");
  Collection chunks(client, database_, "scene_documents.chunks");
  OwnedBson filter, opts;
  bson_append_oid(filter.get(), "files_id", -1, &oid);
  bson_t sort;
  bson_append_document_begin(opts.get(), "sort", -1, &sort);
  BSON_APPEND_INT32(&sort, "n", 1);
  bson_append_document_end(opts.get(), &sort);
  BSON_APPEND_INT32(opts.get(), "batchSize", 8);
  Cursor cursor(mongoc_collection_find_with_opts(chunks.get(), filter.get(), opts.get(), nullptr));
  std::vector<std::uint8_t> out;
  const bson_t* chunk = nullptr;
  std::int64_t next = 0;
  while (cursor.Next(&chunk, uri_text_ + ": GridFS download of scene " + hex)) {
    bson_iter_t it;
    if (!bson_iter_init_find(&it, chunk, "n")) throw IoError(uri_text_ + ": GridFS chunk of " + hex + " without n");
    if (bson_detail::ReadInteger(it, "n") != next++) {
      throw IoError(uri_text_ + ": GridFS chunks of scene " + std::string(hex) + " are missing or out of order");
    }
    if (!bson_iter_init_find(&it, chunk, "data") || !BSON_ITER_HOLDS_BINARY(&it)) {
      throw IoError(uri_text_ + ": GridFS chunk of " + std::string(hex) + " without data");
    }
    bson_subtype_t subtype;
    std::uint32_t length = 0;
    const std::uint8_t* data = nullptr;
    bson_iter_binary(&it, &subtype, &length, &data);
    out.insert(out.end(), data, data + length);
  }
  if (expected >= 0 && static_cast<std::int64_t>(out.size()) != expected) {
    throw IoError(uri_text_ + ": GridFS holds " + std::to_string(out.size()) + " of the " + std::to_string(expected) +
                  " bytes of scene " + hex);
  }
  return out;
}

bool MongoMemory::IsGridFsReference(const bson_t& doc) {
  bson_iter_t it;
  return bson_iter_init_find(&it, &doc, "format") && BSON_ITER_HOLDS_UTF8(&it) &&
         std::string(bson_iter_utf8(&it, nullptr)) == "percas.scene_ref";
}

void MongoMemory::StoreEncoded(const EncodedDocument& d) {
  if (d.kind == EncodedDocument::Kind::kLayer) {
    LoadSceneSummaryOrThrow(d.scene_id);
    Insert("scene_layers", d.bson.data(), d.bson.size());
  } else {
    Insert("scenes", d.bson.data(), d.bson.size());
  }
}

void MongoMemory::LoadSceneSummaryOrThrow(const std::string& id) const {
  if (!bson_oid_is_valid(id.c_str(), id.size())) throw Error(uri_text_ + ": no scene " + id);
  PooledClient client(pool_);
  Collection scenes(client.get(), database_, "scenes");
  OwnedBson filter;
  bson_detail::AppendObjectId(filter.get(), "_id", id, "scene id");
  bson_error_t error;
  const std::int64_t n = mongoc_collection_count_documents(scenes.get(), filter.get(), nullptr, nullptr, nullptr, &error);
  if (n < 0) throw IoError(uri_text_ + ": " + error.message);
  if (n == 0) throw Error(uri_text_ + ": no scene " + id + " to add a layer to");
}

std::vector<StoredScene> MongoMemory::ListScenes(const SceneQuery& query) const {
  PooledClient client(pool_);
  Collection scenes(client.get(), database_, "scenes");
  OwnedBson filter, opts;
  bson_t stamp, sort, projection;
  // Times are datetimes (ms) in MongoDB; the exact ns filter follows below.
  bson_append_document_begin(filter.get(), "frame.stamp", -1, &stamp);
  const auto ms = [](std::int64_t ns, bool up) {
    const std::int64_t q = ns / 1000000;
    return up ? q + 1 : q - 1;
  };
  bson_append_date_time(&stamp, "$gte", -1, query.from_ns == std::numeric_limits<std::int64_t>::min()
                                                ? std::numeric_limits<std::int64_t>::min() / 2
                                                : ms(query.from_ns, false));
  bson_append_date_time(&stamp, "$lte", -1, query.to_ns == std::numeric_limits<std::int64_t>::max()
                                                ? std::numeric_limits<std::int64_t>::max() / 2
                                                : ms(query.to_ns, true));
  bson_append_document_end(filter.get(), &stamp);
  bson_append_document_begin(opts.get(), "sort", -1, &sort);
  BSON_APPEND_INT32(&sort, "frame.stamp", 1);
  BSON_APPEND_INT32(&sort, "stored_at_ns", 1);
  bson_append_document_end(opts.get(), &sort);
  // The views are megabytes: list without them.
  bson_append_document_begin(opts.get(), "projection", -1, &projection);
  BSON_APPEND_INT32(&projection, "views", 0);
  bson_append_document_end(opts.get(), &projection);
  Cursor cursor(mongoc_collection_find_with_opts(scenes.get(), filter.get(), opts.get(), nullptr));
  std::vector<StoredScene> out;
  const bson_t* doc = nullptr;
  while (cursor.Next(&doc, uri_text_ + ": listing scenes")) {
    bson_iter_t root, it;
    bson_iter_init(&root, doc);
    StoredScene s;
    if (bson_detail::FindField(root, "_id", &it) && BSON_ITER_HOLDS_OID(&it)) {
      s.id = bson_detail::ObjectIdHex(*bson_iter_oid(&it));
    }
    const bson_iter_t frame = bson_detail::Recurse(bson_detail::RequireField(root, "frame", ""), false, "frame");
    s.frame_index = static_cast<std::uint64_t>(bson_detail::ReadInteger(bson_detail::RequireField(frame, "index", "frame"), "frame.index"));
    s.frame_id = bson_detail::ReadString(bson_detail::RequireField(frame, "id", "frame"), "frame.id");
    s.source = bson_detail::ReadString(bson_detail::RequireField(frame, "source", "frame"), "frame.source");
    const std::int64_t stamp_ns = bson_detail::ReadInteger(bson_detail::RequireField(frame, "stamp_ns", "frame"), "frame.stamp_ns");
    const std::int64_t stored_ns = bson_detail::ReadInteger(bson_detail::RequireField(root, "stored_at_ns", ""), "stored_at_ns");
    s.time_ns = stamp_ns ? stamp_ns : stored_ns;
    if (s.time_ns < query.from_ns || s.time_ns > query.to_ns) continue;
    const bson_iter_t pipeline = bson_detail::Recurse(bson_detail::RequireField(root, "pipeline", ""), false, "pipeline");
    s.pipeline = bson_detail::ReadString(bson_detail::RequireField(pipeline, "name", "pipeline"), "pipeline.name");
    if (IsGridFsReference(*doc)) {
      s.hypotheses = bson_detail::ReadInteger(bson_detail::RequireField(root, "hypothesis_count", ""), "hypothesis_count");
      s.bytes = bson_detail::ReadInteger(bson_detail::RequireField(root, "document_bytes", ""), "document_bytes");
    } else {
      bson_iter_t hypotheses = bson_detail::Recurse(bson_detail::RequireField(root, "hypotheses", ""), true, "hypotheses");
      while (bson_iter_next(&hypotheses)) ++s.hypotheses;
      s.bytes = doc->len;  // without the views
    }
    out.push_back(std::move(s));
    if (query.limit && out.size() >= query.limit) break;
  }
  return out;
}

std::vector<std::uint8_t> MongoMemory::LoadSceneDocument(const std::string& id) const {
  if (!bson_oid_is_valid(id.c_str(), id.size())) throw Error(uri_text_ + ": no scene " + id);
  PooledClient client(pool_);
  Collection scenes(client.get(), database_, "scenes");
  OwnedBson filter;
  bson_detail::AppendObjectId(filter.get(), "_id", id, "scene id");
  Cursor cursor(mongoc_collection_find_with_opts(scenes.get(), filter.get(), nullptr, nullptr));
  const bson_t* doc = nullptr;
  if (!cursor.Next(&doc, uri_text_ + ": loading scene " + id)) throw Error(uri_text_ + ": no scene " + id);
  if (IsGridFsReference(*doc)) return DownloadFromGridFs(client.get(), *doc);
  return BytesOf(doc);
}

std::vector<std::vector<std::uint8_t>> MongoMemory::LoadSceneLayers(const std::string& scene_id) const {
  PooledClient client(pool_);
  Collection layers(client.get(), database_, "scene_layers");
  OwnedBson filter, opts;
  bson_detail::AppendObjectId(filter.get(), "scene_id", scene_id, "scene id");
  bson_t sort;
  bson_append_document_begin(opts.get(), "sort", -1, &sort);
  BSON_APPEND_INT32(&sort, "stored_at", 1);
  bson_append_document_end(opts.get(), &sort);
  Cursor cursor(mongoc_collection_find_with_opts(layers.get(), filter.get(), opts.get(), nullptr));
  std::vector<std::vector<std::uint8_t>> out;
  const bson_t* doc = nullptr;
  while (cursor.Next(&doc, uri_text_ + ": loading layers of " + scene_id)) out.push_back(BytesOf(doc));
  return out;
}

void MongoMemory::PutObject(const StoredObject& given) {
  // Read first on this (the writer's) thread; another writer between the
  // read and the replace can lose its attributes (no transaction here).
  StoredObject object = given;
  if (object.keep_other_attributes) {
    if (const auto old = FindObject(object.id)) object.attributes = MergeAttributes(old->attributes, object.attributes);
  }
  // Object documents are updated in place, so they hold no binary fields
  // (see docs/memory.md) and are replaced whole, keyed by identity.
  const std::vector<std::uint8_t> stored = EncodeObjectDocument(object);
  bson_t doc;
  bson_init_static(&doc, stored.data(), stored.size());
  PooledClient client(pool_);
  Collection objects(client.get(), database_, "objects");
  OwnedBson filter, opts;
  BSON_APPEND_UTF8(filter.get(), "identity", object.id.c_str());
  BSON_APPEND_BOOL(opts.get(), "upsert", true);
  bson_error_t error;
  if (!mongoc_collection_replace_one(objects.get(), filter.get(), &doc, opts.get(), nullptr, &error)) {
    throw IoError(uri_text_ + ": storing object " + object.id + " failed: " + error.message);
  }
  // Identities found to be this object are stored under it alone now. (A
  // failure here leaves them besides it; storing it again removes them.)
  std::vector<std::string> aliases;
  for (const std::string& alias : object.aliases) {
    if (alias != object.id) aliases.push_back(alias);
  }
  if (aliases.empty()) return;
  OwnedBson removed;
  bson_t child, list;
  bson_append_document_begin(removed.get(), "identity", -1, &child);
  bson_append_array_begin(&child, "$in", -1, &list);
  for (std::size_t k = 0; k < aliases.size(); ++k) {
    bson_append_utf8(&list, std::to_string(k).c_str(), -1, aliases[k].data(), static_cast<int>(aliases[k].size()));
  }
  bson_append_array_end(&child, &list);
  bson_append_document_end(removed.get(), &child);
  if (!mongoc_collection_delete_many(objects.get(), removed.get(), nullptr, nullptr, &error)) {
    throw IoError(uri_text_ + ": removing the aliases of object " + object.id + " failed: " + error.message);
  }
}

std::vector<StoredObject> MongoMemory::ListObjects() const {
  OwnedBson filter;
  return FindDecoded(filter.get());
}

std::optional<StoredObject> MongoMemory::FindObject(const std::string& id) const {
  OwnedBson filter;
  BSON_APPEND_UTF8(filter.get(), "identity", id.c_str());  // the by_identity index
  std::vector<StoredObject> found = FindDecoded(filter.get());
  if (found.empty()) {
    // A former identity, folded into the object that lists it.
    OwnedBson by_alias;
    BSON_APPEND_UTF8(by_alias.get(), "aliases", id.c_str());
    found = FindDecoded(by_alias.get());
  }
  if (found.empty()) return std::nullopt;
  return std::move(found.front());
}

std::vector<StoredObject> MongoMemory::FindDecoded(const bson_t* filter) const {
  PooledClient client(pool_);
  Collection objects(client.get(), database_, "objects");
  OwnedBson opts;
  bson_t sort;
  bson_append_document_begin(opts.get(), "sort", -1, &sort);
  BSON_APPEND_INT32(&sort, "first_seen", 1);
  BSON_APPEND_INT32(&sort, "identity", 1);
  bson_append_document_end(opts.get(), &sort);
  Cursor cursor(mongoc_collection_find_with_opts(objects.get(), filter, opts.get(), nullptr));
  std::vector<StoredObject> out;
  const bson_t* doc = nullptr;
  while (cursor.Next(&doc, uri_text_ + ": listing objects")) {
    try {
      out.push_back(DecodeObjectDocument(bson_get_data(doc), doc->len));
    } catch (const TypeError& e) {
      bson_iter_t id;
      const std::string name = bson_iter_init_find(&id, doc, "identity") && BSON_ITER_HOLDS_UTF8(&id)
                                   ? bson_iter_utf8(&id, nullptr)
                                   : "(without identity)";
      throw IoError(uri_text_ + ": stored object '" + name + "': " + e.what());
    }
  }
  return out;
}

ObjectQueryResult MongoMemory::FindObjects(const ObjectQuery& query) const {
  // The evidences the indexes answer go into the filter ($elemMatch on the
  // attributes array); the rest and the ranking are the reference
  // matcher's, on what the server returns.
  const std::vector<const AttributeConstraint*> indexed = IndexedEvidences(query);
  OwnedBson filter;
  bson_t child, list, element;
  if (!query.states.empty()) {
    bson_append_document_begin(filter.get(), "state", -1, &child);
    bson_append_array_begin(&child, "$in", -1, &list);
    for (std::size_t k = 0; k < query.states.size(); ++k) {
      BSON_APPEND_UTF8(&list, std::to_string(k).c_str(), query.states[k].c_str());
    }
    bson_append_array_end(&child, &list);
    bson_append_document_end(filter.get(), &child);
  }
  // Only bounds that were asked: an open one would be a comparison with
  // INT64_MIN, which not every MongoDB-compatible server takes.
  const bool after = query.seen_after_ns != std::numeric_limits<std::int64_t>::min();
  const bool before = query.seen_before_ns != std::numeric_limits<std::int64_t>::max();
  if (after || before) {
    bson_append_document_begin(filter.get(), "last_seen_ns", -1, &child);
    if (after) BSON_APPEND_INT64(&child, "$gte", query.seen_after_ns);
    if (before) BSON_APPEND_INT64(&child, "$lte", query.seen_before_ns);
    bson_append_document_end(filter.get(), &child);
  }
  if (!indexed.empty()) {
    static const char* kOps[] = {"$eq", "$ne", "$lt", "$lte", "$gt", "$gte"};
    bson_append_array_begin(filter.get(), query.partial ? "$or" : "$and", -1, &list);
    for (std::size_t k = 0; k < indexed.size(); ++k) {
      const AttributeConstraint& c = *indexed[k];
      bson_t attributes, match, number;
      bson_append_document_begin(&list, std::to_string(k).c_str(), -1, &element);
      bson_append_document_begin(&element, "attributes", -1, &attributes);
      bson_append_document_begin(&attributes, "$elemMatch", -1, &match);
      BSON_APPEND_UTF8(&match, "key", c.key.c_str());
      if (c.numeric()) {
        bson_append_document_begin(&match, "number", -1, &number);
        BSON_APPEND_DOUBLE(&number, kOps[static_cast<int>(c.op)], c.number);
        bson_append_document_end(&match, &number);
        BSON_APPEND_UTF8(&match, "value", "");  // a number, not a symbol
      } else {
        BSON_APPEND_UTF8(&match, "value", c.value.c_str());
      }
      bson_append_document_end(&attributes, &match);
      bson_append_document_end(&element, &attributes);
      bson_append_document_end(&list, &element);
    }
    bson_append_array_end(filter.get(), &list);
  }
  return MatchObjects(FindDecoded(filter.get()), query);
}

MemoryStats MongoMemory::Stats() const {
  MemoryStats stats;
  const auto scenes = ListScenes({});
  stats.scenes = static_cast<std::int64_t>(scenes.size());
  for (const auto& s : scenes) stats.scene_bytes += s.bytes;
  if (!scenes.empty()) {
    stats.first_ns = scenes.front().time_ns;
    stats.last_ns = scenes.back().time_ns;
  }
  stats.objects = static_cast<std::int64_t>(ListObjects().size());
  return stats;
}

void MongoMemory::ForEachDocument(const std::string& collection_name,
                                  const std::function<void(const std::uint8_t*, std::size_t)>& visit) const {
  if (collection_name != "scenes" && collection_name != "scene_layers" && collection_name != "objects") {
    throw ConfigError("collection '" + collection_name + "': expected scenes, scene_layers or objects");
  }
  PooledClient client(pool_);
  Collection collection(client.get(), database_, collection_name.c_str());
  OwnedBson filter;
  Cursor cursor(mongoc_collection_find_with_opts(collection.get(), filter.get(), nullptr, nullptr));
  const bson_t* doc = nullptr;
  while (cursor.Next(&doc, uri_text_ + ": reading " + collection_name)) {
    if (collection_name == "scenes" && IsGridFsReference(*doc)) {
      const auto full = DownloadFromGridFs(client.get(), *doc);
      visit(full.data(), full.size());
    } else {
      visit(bson_get_data(doc), doc->len);
    }
  }
}

}  // namespace percas

namespace percas {
namespace {

std::string StringField(const bson_t* doc, const char* key) {
  bson_iter_t it;
  if (!bson_iter_init_find(&it, doc, key) || !BSON_ITER_HOLDS_UTF8(&it)) return "";
  std::uint32_t n = 0;
  const char* text = bson_iter_utf8(&it, &n);
  return std::string(text, n);
}

std::int64_t IntField(const bson_t* doc, const char* key) {
  bson_iter_t it;
  if (!bson_iter_init_find(&it, doc, key)) return 0;
  if (BSON_ITER_HOLDS_INT64(&it)) return bson_iter_int64(&it);
  if (BSON_ITER_HOLDS_INT32(&it)) return bson_iter_int32(&it);
  if (BSON_ITER_HOLDS_DOUBLE(&it)) return static_cast<std::int64_t>(bson_iter_double(&it));
  return 0;
}

// A job's _id is the ObjectId its 24 hex digits spell, as scenes' are. Its
// times are doubles (ns, exact to a quarter of a microsecond today): the
// MongoDB test server compares 64-bit integers above 2^53 wrongly.
void AppendJobId(bson_t* doc, const std::string& id) { bson_detail::AppendObjectId(doc, "_id", id, "job id"); }

// {state: leased, lease_expires_ns: {$gte: now}}: the leases a live worker holds.
void AppendLiveLease(bson_t* filter, std::int64_t now_ns) {
  bson_t range;
  BSON_APPEND_UTF8(filter, "state", "leased");
  bson_append_document_begin(filter, "lease_expires_ns", -1, &range);
  BSON_APPEND_DOUBLE(&range, "$gte", static_cast<double>(now_ns));
  bson_append_document_end(filter, &range);
}

Job JobOf(const bson_t* doc) {
  Job j;
  bson_iter_t id;
  if (bson_iter_init_find(&id, doc, "_id") && BSON_ITER_HOLDS_OID(&id)) j.id = bson_detail::ObjectIdHex(*bson_iter_oid(&id));
  j.spec.pipeline = StringField(doc, "pipeline");
  j.spec.step = StringField(doc, "step");
  j.spec.scene_id = StringField(doc, "scene_id");
  j.spec.object_id = StringField(doc, "object_id");
  j.spec.priority = static_cast<int>(IntField(doc, "priority"));
  if (const auto state = JobStateNamed(StringField(doc, "state"))) j.state = *state;
  j.lease_owner = StringField(doc, "lease_owner");
  j.lease_expires_ns = IntField(doc, "lease_expires_ns");
  j.not_before_ns = IntField(doc, "not_before_ns");
  j.attempts = static_cast<int>(IntField(doc, "attempts"));
  j.failures = static_cast<int>(IntField(doc, "failures"));
  j.last_error = StringField(doc, "last_error");
  j.enqueued_ns = IntField(doc, "enqueued_ns");
  j.started_ns = IntField(doc, "started_ns");
  j.finished_ns = IntField(doc, "finished_ns");
  return j;
}

// {_id, state: leased, lease_owner}: a job while `worker` holds it.
void HeldBy(bson_t* filter, const std::string& id, const std::string& worker) {
  AppendJobId(filter, id);
  BSON_APPEND_UTF8(filter, "state", "leased");
  BSON_APPEND_UTF8(filter, "lease_owner", worker.c_str());
}

}  // namespace

// Updates the job documents `filter` matches (one or all); returns how
// many matched. Throws IoError naming what failed.
std::int64_t MongoMemory::UpdateJobs(const bson_t* filter, const bson_t* update, bool many,
                                     const std::string& what) const {
  PooledClient client(pool_);
  Collection jobs(client.get(), database_, "jobs");
  OwnedBson reply;
  bson_error_t error;
  const bool ok = many ? mongoc_collection_update_many(jobs.get(), filter, update, nullptr, reply.get(), &error)
                       : mongoc_collection_update_one(jobs.get(), filter, update, nullptr, reply.get(), &error);
  if (!ok) throw IoError(uri_text_ + ": " + what + ": " + error.message);
  return IntField(reply.get(), "matchedCount");
}

// findAndModify on jobs: the document after the update, or nullopt.
std::optional<Job> MongoMemory::ModifyJob(const bson_t* query, const bson_t* sort, const bson_t* update,
                                          const std::string& what) const {
  PooledClient client(pool_);
  Collection jobs(client.get(), database_, "jobs");
  mongoc_find_and_modify_opts_t* opts = mongoc_find_and_modify_opts_new();
  if (sort) mongoc_find_and_modify_opts_set_sort(opts, sort);
  mongoc_find_and_modify_opts_set_update(opts, update);
  mongoc_find_and_modify_opts_set_flags(opts, MONGOC_FIND_AND_MODIFY_RETURN_NEW);
  OwnedBson reply;
  bson_error_t error;
  const bool ok = mongoc_collection_find_and_modify_with_opts(jobs.get(), query, opts, reply.get(), &error);
  mongoc_find_and_modify_opts_destroy(opts);
  if (!ok) throw IoError(uri_text_ + ": " + what + ": " + error.message);
  bson_iter_t it;
  if (!bson_iter_init_find(&it, reply.get(), "value") || !BSON_ITER_HOLDS_DOCUMENT(&it)) return std::nullopt;
  std::uint32_t length = 0;
  const std::uint8_t* data = nullptr;
  bson_iter_document(&it, &length, &data);
  bson_t value;
  if (!bson_init_static(&value, data, length)) return std::nullopt;
  return JobOf(&value);
}

bool MongoMemory::EnqueueJob(const JobSpec& spec, std::int64_t now_ns) {
  const std::string id = JobId(spec);
  OwnedBson doc;
  AppendJobId(doc.get(), id);
  BSON_APPEND_UTF8(doc.get(), "pipeline", spec.pipeline.c_str());
  BSON_APPEND_UTF8(doc.get(), "step", spec.step.c_str());
  BSON_APPEND_UTF8(doc.get(), "scene_id", spec.scene_id.c_str());
  BSON_APPEND_UTF8(doc.get(), "object_id", spec.object_id.c_str());
  BSON_APPEND_INT32(doc.get(), "priority", spec.priority);
  BSON_APPEND_UTF8(doc.get(), "state", "queued");
  BSON_APPEND_UTF8(doc.get(), "lease_owner", "");
  BSON_APPEND_DOUBLE(doc.get(), "lease_expires_ns", static_cast<double>(0));
  BSON_APPEND_DOUBLE(doc.get(), "not_before_ns", static_cast<double>(0));
  BSON_APPEND_INT32(doc.get(), "attempts", 0);
  BSON_APPEND_INT32(doc.get(), "failures", 0);
  BSON_APPEND_UTF8(doc.get(), "last_error", "");
  BSON_APPEND_DOUBLE(doc.get(), "enqueued_ns", static_cast<double>(now_ns));
  BSON_APPEND_DOUBLE(doc.get(), "started_ns", static_cast<double>(0));
  BSON_APPEND_DOUBLE(doc.get(), "finished_ns", static_cast<double>(0));
  PooledClient client(pool_);
  Collection jobs(client.get(), database_, "jobs");
  bson_error_t error;
  if (mongoc_collection_insert_one(jobs.get(), doc.get(), nullptr, nullptr, &error)) return true;
  if (error.code == 11000) return false;  // the same job, already queued (or done)
  throw IoError(uri_text_ + ": enqueueing job " + id + ": " + error.message);
}

std::optional<Job> MongoMemory::ClaimJob(const std::string& worker, const std::vector<std::string>& pipelines,
                                         std::int64_t lease_ns, std::int64_t now_ns) {
  if (pipelines.empty()) return std::nullopt;
  // The scenes live leases hold: skipped (their layers would clash).
  std::vector<std::string> held;
  {
    PooledClient client(pool_);
    Collection jobs(client.get(), database_, "jobs");
    OwnedBson filter, opts;
    bson_t projection;
    AppendLiveLease(filter.get(), now_ns);
    bson_append_document_begin(opts.get(), "projection", -1, &projection);
    BSON_APPEND_INT32(&projection, "scene_id", 1);
    bson_append_document_end(opts.get(), &projection);
    Cursor cursor(mongoc_collection_find_with_opts(jobs.get(), filter.get(), opts.get(), nullptr));
    const bson_t* doc = nullptr;
    while (cursor.Next(&doc, uri_text_ + ": listing leased jobs")) held.push_back(StringField(doc, "scene_id"));
  }
  OwnedBson query, sort, update;
  bson_t in, list, nin, nlist, any, a, b, t;
  bson_append_document_begin(query.get(), "pipeline", -1, &in);
  bson_append_array_begin(&in, "$in", -1, &list);
  for (std::size_t k = 0; k < pipelines.size(); ++k) {
    BSON_APPEND_UTF8(&list, std::to_string(k).c_str(), pipelines[k].c_str());
  }
  bson_append_array_end(&in, &list);
  bson_append_document_end(query.get(), &in);
  bson_append_document_begin(query.get(), "scene_id", -1, &nin);
  bson_append_array_begin(&nin, "$nin", -1, &nlist);
  for (std::size_t k = 0; k < held.size(); ++k) BSON_APPEND_UTF8(&nlist, std::to_string(k).c_str(), held[k].c_str());
  bson_append_array_end(&nin, &nlist);
  bson_append_document_end(query.get(), &nin);
  bson_append_array_begin(query.get(), "$or", -1, &any);
  bson_append_document_begin(&any, "0", -1, &a);
  BSON_APPEND_UTF8(&a, "state", "queued");
  bson_append_document_begin(&a, "not_before_ns", -1, &t);
  BSON_APPEND_DOUBLE(&t, "$lte", static_cast<double>(now_ns));
  bson_append_document_end(&a, &t);
  bson_append_document_end(&any, &a);
  bson_append_document_begin(&any, "1", -1, &b);
  BSON_APPEND_UTF8(&b, "state", "leased");
  bson_append_document_begin(&b, "lease_expires_ns", -1, &t);
  BSON_APPEND_DOUBLE(&t, "$lt", static_cast<double>(now_ns));
  bson_append_document_end(&b, &t);
  bson_append_document_end(&any, &b);
  bson_append_array_end(query.get(), &any);
  BSON_APPEND_INT32(sort.get(), "priority", -1);
  BSON_APPEND_INT32(sort.get(), "enqueued_ns", 1);
  BSON_APPEND_INT32(sort.get(), "_id", 1);
  bson_t set, inc;
  bson_append_document_begin(update.get(), "$set", -1, &set);
  BSON_APPEND_UTF8(&set, "state", "leased");
  BSON_APPEND_UTF8(&set, "lease_owner", worker.c_str());
  BSON_APPEND_DOUBLE(&set, "lease_expires_ns", static_cast<double>(now_ns + lease_ns));
  BSON_APPEND_DOUBLE(&set, "started_ns", static_cast<double>(now_ns));
  bson_append_document_end(update.get(), &set);
  bson_append_document_begin(update.get(), "$inc", -1, &inc);
  BSON_APPEND_INT32(&inc, "attempts", 1);
  bson_append_document_end(update.get(), &inc);
  std::optional<Job> job = ModifyJob(query.get(), sort.get(), update.get(), "claiming a job");
  if (!job) return std::nullopt;
  // Another worker may have leased a job of the same scene between the two
  // reads: then this one gives its claim back (both may; a later claim
  // gets it), so that two never run on one scene.
  PooledClient client(pool_);
  Collection jobs(client.get(), database_, "jobs");
  OwnedBson leased;
  BSON_APPEND_UTF8(leased.get(), "scene_id", job->spec.scene_id.c_str());
  AppendLiveLease(leased.get(), now_ns);
  bson_error_t error;
  const std::int64_t live_leases =
      mongoc_collection_count_documents(jobs.get(), leased.get(), nullptr, nullptr, nullptr, &error);
  if (live_leases < 0) throw IoError(uri_text_ + ": checking the scene of job " + job->id + ": " + error.message);
  if (live_leases > 1) {  // this claim is one of them
    ReleaseJob(job->id, worker);
    return std::nullopt;
  }
  return job;
}

bool MongoMemory::RenewJob(const std::string& id, const std::string& worker, std::int64_t lease_ns,
                           std::int64_t now_ns) {
  OwnedBson filter, update;
  HeldBy(filter.get(), id, worker);
  bson_t set;
  bson_append_document_begin(update.get(), "$set", -1, &set);
  BSON_APPEND_DOUBLE(&set, "lease_expires_ns", static_cast<double>(now_ns + lease_ns));
  bson_append_document_end(update.get(), &set);
  return UpdateJobs(filter.get(), update.get(), false, "renewing job " + id) > 0;
}

bool MongoMemory::CompleteJob(const std::string& id, const std::string& worker, std::int64_t now_ns) {
  OwnedBson filter, update;
  HeldBy(filter.get(), id, worker);
  bson_t set;
  bson_append_document_begin(update.get(), "$set", -1, &set);
  BSON_APPEND_UTF8(&set, "state", "done");
  BSON_APPEND_DOUBLE(&set, "finished_ns", static_cast<double>(now_ns));
  BSON_APPEND_UTF8(&set, "last_error", "");
  bson_append_document_end(update.get(), &set);
  return UpdateJobs(filter.get(), update.get(), false, "completing job " + id) > 0;
}

bool MongoMemory::FailJob(const std::string& id, const std::string& worker, const std::string& error,
                          std::int64_t retry_after_ns, int max_failures, std::int64_t now_ns) {
  // Counted while still held, then queued again or quarantined: no other
  // worker can take it in between.
  OwnedBson filter, count;
  HeldBy(filter.get(), id, worker);
  bson_t inc, set;
  bson_append_document_begin(count.get(), "$inc", -1, &inc);
  BSON_APPEND_INT32(&inc, "failures", 1);
  bson_append_document_end(count.get(), &inc);
  bson_append_document_begin(count.get(), "$set", -1, &set);
  BSON_APPEND_UTF8(&set, "last_error", error.c_str());
  bson_append_document_end(count.get(), &set);
  const std::optional<Job> failed = ModifyJob(filter.get(), nullptr, count.get(), "recording a failure of job " + id);
  if (!failed) return false;
  const bool quarantine = failed->failures >= max_failures;
  OwnedBson after;
  bson_append_document_begin(after.get(), "$set", -1, &set);
  BSON_APPEND_UTF8(&set, "state", quarantine ? "quarantined" : "queued");
  BSON_APPEND_UTF8(&set, "lease_owner", "");
  BSON_APPEND_DOUBLE(&set, "not_before_ns", static_cast<double>(now_ns + retry_after_ns));
  BSON_APPEND_DOUBLE(&set, "finished_ns", static_cast<double>(quarantine ? now_ns : 0));
  bson_append_document_end(after.get(), &set);
  return UpdateJobs(filter.get(), after.get(), false, "recording a failure of job " + id) > 0;
}

bool MongoMemory::ReleaseJob(const std::string& id, const std::string& worker) {
  OwnedBson filter, update;
  HeldBy(filter.get(), id, worker);
  bson_t set, inc;
  bson_append_document_begin(update.get(), "$set", -1, &set);
  BSON_APPEND_UTF8(&set, "state", "queued");
  BSON_APPEND_UTF8(&set, "lease_owner", "");
  bson_append_document_end(update.get(), &set);
  bson_append_document_begin(update.get(), "$inc", -1, &inc);
  BSON_APPEND_INT32(&inc, "attempts", -1);
  bson_append_document_end(update.get(), &inc);
  return UpdateJobs(filter.get(), update.get(), false, "releasing job " + id) > 0;
}

std::vector<Job> MongoMemory::ListJobs(std::optional<JobState> state) const {
  PooledClient client(pool_);
  Collection jobs(client.get(), database_, "jobs");
  OwnedBson filter, opts;
  if (state) BSON_APPEND_UTF8(filter.get(), "state", std::string(EnumName(*state)).c_str());
  bson_t sort;
  bson_append_document_begin(opts.get(), "sort", -1, &sort);
  BSON_APPEND_INT32(&sort, "enqueued_ns", 1);
  BSON_APPEND_INT32(&sort, "_id", 1);
  bson_append_document_end(opts.get(), &sort);
  Cursor cursor(mongoc_collection_find_with_opts(jobs.get(), filter.get(), opts.get(), nullptr));
  std::vector<Job> out;
  const bson_t* doc = nullptr;
  while (cursor.Next(&doc, uri_text_ + ": listing jobs")) out.push_back(JobOf(doc));
  return out;
}

std::optional<Job> MongoMemory::FindJob(const std::string& id) const {
  PooledClient client(pool_);
  Collection jobs(client.get(), database_, "jobs");
  OwnedBson filter;
  AppendJobId(filter.get(), id);
  Cursor cursor(mongoc_collection_find_with_opts(jobs.get(), filter.get(), nullptr, nullptr));
  const bson_t* doc = nullptr;
  if (!cursor.Next(&doc, uri_text_ + ": finding job " + id)) return std::nullopt;
  return JobOf(doc);
}

std::int64_t MongoMemory::RetryQuarantinedJobs(std::int64_t now_ns) {
  OwnedBson filter, update;
  BSON_APPEND_UTF8(filter.get(), "state", "quarantined");
  bson_t set;
  bson_append_document_begin(update.get(), "$set", -1, &set);
  BSON_APPEND_UTF8(&set, "state", "queued");
  BSON_APPEND_INT32(&set, "failures", 0);
  BSON_APPEND_DOUBLE(&set, "not_before_ns", static_cast<double>(now_ns));
  BSON_APPEND_DOUBLE(&set, "finished_ns", static_cast<double>(0));
  bson_append_document_end(update.get(), &set);
  return UpdateJobs(filter.get(), update.get(), true, "queueing quarantined jobs again");
}

std::int64_t MongoMemory::PurgeDoneJobs() {
  PooledClient client(pool_);
  Collection jobs(client.get(), database_, "jobs");
  OwnedBson filter, reply;
  BSON_APPEND_UTF8(filter.get(), "state", "done");
  bson_error_t error;
  if (!mongoc_collection_delete_many(jobs.get(), filter.get(), nullptr, reply.get(), &error)) {
    throw IoError(uri_text_ + ": removing done jobs: " + error.message);
  }
  return IntField(reply.get(), "deletedCount");
}

namespace {

// Wakes a worker on a change stream of the jobs collection (MongoDB
// replica sets and sharded clusters; docs/workers.md, "Wake-up"). The
// stream is opened at the first Wait and kept, so that a job enqueued
// while the worker claims is seen at its next Wait. A standalone server
// (or one without the $changeStream stage) answers the opening with an
// error: from then on it polls. A lost connection drops the stream; it is
// opened again at the next Wait.
class ChangeStreamWakeup final : public JobWakeup {
 public:
  ChangeStreamWakeup(mongoc_client_pool_t* pool, std::string database)
      : pool_(pool), database_(std::move(database)) {}
  ~ChangeStreamWakeup() override { Close(); }
  ChangeStreamWakeup(const ChangeStreamWakeup&) = delete;
  ChangeStreamWakeup& operator=(const ChangeStreamWakeup&) = delete;

  void Wait(std::chrono::milliseconds timeout) override {
    if (!polling_reason_.empty() || (!stream_ && !Open(timeout))) {
      JobWakeup::Wait(timeout);
      return;
    }
    const bson_t* change = nullptr;
    if (mongoc_change_stream_next(stream_, &change)) return;  // a job was added or changed
    if (Failed()) JobWakeup::Wait(timeout);
    // else: nothing within the timeout (the server's maxAwaitTimeMS)
  }

  std::string Mode() const override {
    return polling_reason_.empty() ? "change stream" : "polling (" + polling_reason_ + ")";
  }

 private:
  bool Open(std::chrono::milliseconds timeout) {
    client_ = std::make_unique<PooledClient>(pool_);
    collection_ = std::make_unique<Collection>(client_->get(), database_, "jobs");
    // New jobs, and jobs queued again (a retry, a released lease).
    // (A claim, which sets "leased", wakes nobody.)
    bson_t* pipeline = BCON_NEW("pipeline", "[", "{", "$match", "{", "$or", "[", "{", "operationType", "insert", "}",
                                "{", "operationType", "replace", "}", "{", "updateDescription.updatedFields.state",
                                "queued", "}", "]", "}", "}", "]");
    bson_t* options = BCON_NEW("maxAwaitTimeMS", BCON_INT64(static_cast<std::int64_t>(timeout.count())));
    stream_ = mongoc_collection_watch(collection_->get(), pipeline, options);
    bson_destroy(pipeline);
    bson_destroy(options);
    return !Failed();
  }

  // True (and the stream closed) when it failed; a server's refusal makes
  // the wake-up poll for good.
  bool Failed() {
    bson_error_t error;
    const bson_t* reply = nullptr;
    if (!stream_ || !mongoc_change_stream_error_document(stream_, &error, &reply)) return false;
    const bool connection = error.domain == MONGOC_ERROR_STREAM || error.domain == MONGOC_ERROR_SERVER_SELECTION ||
                            error.domain == MONGOC_ERROR_CLIENT;
    if (!connection) {
      polling_reason_ = std::string("the server has no change streams: ") + error.message;
    }
    Close();
    return true;
  }

  void Close() {
    if (stream_) mongoc_change_stream_destroy(stream_);
    stream_ = nullptr;
    collection_.reset();  // before its client goes back to the pool
    client_.reset();
  }

  mongoc_client_pool_t* pool_;
  std::string database_;
  std::unique_ptr<PooledClient> client_;  // held while the stream is open
  std::unique_ptr<Collection> collection_;
  mongoc_change_stream_t* stream_ = nullptr;
  std::string polling_reason_;
};

}  // namespace

std::unique_ptr<JobWakeup> MongoMemory::WatchJobs() const {
  return std::make_unique<ChangeStreamWakeup>(pool_, database_);
}

}  // namespace percas
