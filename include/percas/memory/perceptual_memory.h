#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "percas/memory/object_attribute.h"
#include "percas/memory/job.h"
#include "percas/memory/job_wakeup.h"
#include "percas/memory/object_query.h"
#include "percas/memory/scene_codec.h"

namespace percas {

// One stored scene, as listed (the document itself is loaded on demand).
struct StoredScene {
  std::string id;                 // 24 hex digits (a BSON ObjectId), the same in every store
  std::int64_t time_ns = 0;       // the frame's stamp, or when it was stored when the frame has none
  std::uint64_t frame_index = 0;
  std::string frame_id;
  std::string source;
  std::string pipeline;
  std::int64_t hypotheses = 0;
  std::int64_t bytes = 0;         // document size
};

struct SceneQuery {
  std::int64_t from_ns = std::numeric_limits<std::int64_t>::min();  // time_ns range, inclusive
  std::int64_t to_ns = std::numeric_limits<std::int64_t>::max();
  std::size_t limit = 0;  // 0: all
};

// One remembered object (the belief state; filled by identity resolution).
struct StoredObject {
  std::string id;      // the object's identity
  std::string state;   // present, occluded or gone
  std::int64_t first_seen_ns = 0;
  std::int64_t last_seen_ns = 0;
  std::vector<std::uint8_t> document;  // BSON: accumulated annotations, last pose, scenes
  ObjectPose pose;                      // the last sighting's box pose
  std::vector<ObjectAttribute> attributes;  // what queries match, with provenance
  // Identities found later to be this object (late merges, oldest first).
  // Storing the object removes their object documents: each object is
  // stored once, under its oldest identity.
  std::vector<std::string> aliases{};
  // For PutObject only (not stored): the attributes of keys this object
  // has none of are kept from the stored one, as another writer (a
  // worker's asynchronous step) left them. Read and merged by the store,
  // on the writing thread, in the write's transaction where it has one.
  bool keep_other_attributes = false;
};

// The stored form of an object, the same in every store and in exports:
// {identity, state, first_seen, last_seen (datetimes), first_seen_ns,
// last_seen_ns, pose, attributes, aliases, belief: document}; objects
// stored before queries existed have no pose or attributes, and objects
// without late merges no aliases: they read as none. Throws TypeError
// naming the field.
std::vector<std::uint8_t> EncodeObjectDocument(const StoredObject& object);
StoredObject DecodeObjectDocument(const std::uint8_t* data, std::size_t size);

struct MemoryStats {
  std::int64_t scenes = 0;
  std::int64_t objects = 0;
  std::int64_t scene_bytes = 0;
  std::int64_t first_ns = 0;  // time_ns range of the scenes (0 when empty)
  std::int64_t last_ns = 0;
};

// A scene or layer document ready for a store, with the fields stores index
// it by. Encoding is separate from storing so that a background writer can
// store what the pipeline thread encoded.
struct EncodedDocument {
  enum class Kind { kScene, kLayer };
  Kind kind = Kind::kScene;
  std::string id;        // the document's _id (24 hex digits)
  std::string scene_id;  // layers: the scene they belong to
  std::int64_t time_ns = 0;
  std::int64_t stored_at_ns = 0;
  std::uint64_t frame_index = 0;
  std::string frame_id;
  std::string source;
  std::string pipeline;
  std::int64_t hypotheses = 0;
  std::vector<std::pair<std::string, std::int64_t>> types;  // annotation type → count
  std::vector<std::uint8_t> bson;
};

// Encodes a frame as a new scene (info.id and stored_at_ns are filled in
// when empty), or, for a CAS loaded from a memory, what it gained as a layer.
EncodedDocument EncodeSceneDocument(const Cas& cas, SceneInfo info, const SceneCodecOptions& options = {});
EncodedDocument EncodeLayerDocument(const Cas& cas, SceneInfo info);

// The robot's perceptual memory: every analysed frame as a scene document
// and every remembered object (docs/memory.md). Stores are chosen by URI
// (OpenMemory). StoreScene returns only once the scene is stored as the
// store promises (embedded: committed to the file), so what was
// acknowledged survives a crash of the process.
class PerceptualMemory {
 public:
  virtual ~PerceptualMemory() = default;

  virtual const std::string& uri() const noexcept = 0;

  // Stores an encoded scene or layer; returns once it is stored as the store
  // promises. Throws IoError when the store cannot be reached or written
  // (retrying may help), Error when the document can never be stored
  // (a layer of an unknown scene, a duplicate id).
  virtual void StoreEncoded(const EncodedDocument& document) = 0;

  // Stores the frame; returns its scene id. `info.id` is set when empty.
  std::string StoreScene(const Cas& cas, SceneInfo info, const SceneCodecOptions& options = {}) {
    EncodedDocument document = EncodeSceneDocument(cas, std::move(info), options);
    StoreEncoded(document);
    return document.id;
  }
  virtual std::vector<StoredScene> ListScenes(const SceneQuery& query = {}) const = 0;
  // The scene document; throws Error naming the id when there is none.
  virtual std::vector<std::uint8_t> LoadSceneDocument(const std::string& id) const = 0;

  // Stores what a replay added to a scene of this memory (cas.origin()
  // names it) as a layer beside it; returns the layer's id. Throws Error
  // when the scene is not in this memory.
  std::string StoreSceneLayer(const Cas& cas, SceneInfo info) {
    EncodedDocument document = EncodeLayerDocument(cas, std::move(info));
    StoreEncoded(document);
    return document.id;
  }
  // The layers of a scene, oldest first.
  virtual std::vector<std::vector<std::uint8_t>> LoadSceneLayers(const std::string& scene_id) const = 0;

  virtual void PutObject(const StoredObject& object) = 0;  // inserts or replaces by id
  // Several at once (one transaction where the store has them).
  virtual void PutObjects(const std::vector<StoredObject>& objects) {
    for (const auto& o : objects) PutObject(o);
  }
  // Merges `attributes` into the stored object's (MergeAttributes: its
  // other keys stay), leaving the rest of it as it is; false when there is
  // no such object. A worker's results reach a belief so, whatever the
  // frame loop wrote meanwhile. This default reads and replaces; the
  // embedded store does both in one transaction.
  virtual bool MergeObjectAttributes(const std::string& id, const std::vector<ObjectAttribute>& attributes);
  virtual std::vector<StoredObject> ListObjects() const = 0;
  // One remembered object by identity, or by a former identity that a
  // late merge folded into it (its aliases: a query or a worker's result
  // naming the old identity reaches the object), or nullopt. This default
  // scans ListObjects; stores look it up by key.
  virtual std::optional<StoredObject> FindObject(const std::string& id) const;
  // The remembered objects a query matches, ranked (docs/queries.md). Stores
  // push the constraints down to their indexes; this default scans
  // ListObjects and is the reference they are tested against.
  virtual ObjectQueryResult FindObjects(const ObjectQuery& query) const;

  virtual MemoryStats Stats() const = 0;

  // The job queue of asynchronous steps (docs/workers.md), in the same
  // store as the scenes. A store without one throws ConfigError naming it.
  // Adds the job unless one with its id is there (done or not): true when
  // added.
  virtual bool EnqueueJob(const JobSpec& spec, std::int64_t now_ns);
  // Leases the highest-priority, oldest claimable job of `pipelines`
  // (queued and past its backoff, or leased with the lease run out) to
  // `worker` until now + lease, atomically: two workers never hold one job,
  // nor two jobs of one scene at once (their layers would clash).
  virtual std::optional<Job> ClaimJob(const std::string& worker, const std::vector<std::string>& pipelines,
                                      std::int64_t lease_ns, std::int64_t now_ns);
  // While `worker` holds the lease: extends it (Renew), marks the job done
  // (Complete), records a failure (Fail: queued again after
  // `retry_after_ns`, quarantined with the error at `max_failures`), or
  // gives it back unfinished (Release). False when `worker` no longer
  // holds it (its lease ran out and another claimed it).
  virtual bool RenewJob(const std::string& id, const std::string& worker, std::int64_t lease_ns, std::int64_t now_ns);
  virtual bool CompleteJob(const std::string& id, const std::string& worker, std::int64_t now_ns);
  virtual bool FailJob(const std::string& id, const std::string& worker, const std::string& error,
                       std::int64_t retry_after_ns, int max_failures, std::int64_t now_ns);
  virtual bool ReleaseJob(const std::string& id, const std::string& worker);
  // Oldest first; every state when `state` is empty.
  virtual std::vector<Job> ListJobs(std::optional<JobState> state = std::nullopt) const;
  // One job by id (JobId), or nullopt. The default looks through ListJobs.
  virtual std::optional<Job> FindJob(const std::string& id) const;
  virtual JobStats JobsStats(std::int64_t now_ns) const;
  // Quarantined jobs queued again with their failures forgotten; done
  // jobs removed (their results stay). Each returns how many.
  virtual std::int64_t RetryQuarantinedJobs(std::int64_t now_ns);
  virtual std::int64_t PurgeDoneJobs();
  // How a worker thread waits for new jobs: polling by default; a store
  // that can report changes (MongoDB change streams) wakes it sooner. The
  // result must not outlive the memory.
  virtual std::unique_ptr<JobWakeup> WatchJobs() const;

  // Raw documents of a collection ("scenes", "scene_layers" or "objects"), for export and
  // import between stores. InsertDocument checks a document, keeps its own
  // _id and stores it through StoreEncoded or PutObject, the same in every
  // store; a layer's scene must be stored first.
  virtual void ForEachDocument(const std::string& collection,
                               const std::function<void(const std::uint8_t*, std::size_t)>& visit) const = 0;
  void InsertDocument(const std::string& collection, const std::uint8_t* data, std::size_t size);
  // The checks of InsertDocument without storing (export uses them so that
  // it never writes what import would refuse). Throws Error naming the problem.
  static void CheckDocument(const std::string& collection, const std::uint8_t* data, std::size_t size);
};

// `uri` with the password of any user:password@ part replaced by ***, for
// everything that shows or logs a URI (messages, summaries, uri()).
std::string RedactUri(const std::string& uri);

// kReadOnly opens an existing memory without changing it (and fails when
// there is none); kReadWrite creates it when absent.
enum class MemoryAccess { kReadWrite, kReadOnly };

// Opens (creating when absent, unless read-only) the store a URI names:
//   sqlite:PATH, or a plain PATH   the embedded store, one SQLite file
//   mongodb://host:port/db         a MongoDB database (default db: percas)
// Throws ConfigError for an unknown scheme and IoError naming the file when
// it is not a percas memory (another SQLite database, a truncated or
// foreign file); a store never changes a file it did not create.
std::unique_ptr<PerceptualMemory> OpenMemory(const std::string& uri,
                                             MemoryAccess access = MemoryAccess::kReadWrite);

// A scene decoded into a CAS with its layers applied, oldest first, and its
// origin set (so that a replay's additions become a new layer).
DecodedScene LoadScene(const PerceptualMemory& memory, const std::string& id, const Registry& registry);

}  // namespace percas
