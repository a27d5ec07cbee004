#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>

#include "identity_resolution/feature_motion.h"
#include "identity_resolution/identity_tracker.h"
#include "identity_resolution/view_cut.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/cas/depth_cloud.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/memory/scene_codec.h"
#include "percas/plugin.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/identity_aliases.h"
#include "percas/typesystem/identity_candidates.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/typesystem/shape_label.h"

namespace percas::annotators {

using identity::Observation;

class IdentityResolution final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<IdentityResolution>& spec) {
    spec.Doc("Resolves each hypothesis to a long-lived object (percas.ObjectIdentity; the annotation's "
             "confidence is the match probability) by one global assignment per frame over weighted "
             "position, colour, size and shape distances, and keeps the belief state: present, occluded "
             "or gone, by looking at each unseen object's place in the depth data. An object without a "
             "look-alike that was seen to leave keeps its identity wherever it reappears; look-alikes away "
             "from their places, and objects moved while out of view, are new objects with "
             "percas.IdentityCandidates naming what they may be. A new identity that later shows to be one "
             "gone object come back (it alone looks like it, and the two were never seen at once) is folded "
             "into that object's: its hypotheses carry percas.IdentityAliases naming the former ids, and the "
             "memory keeps the object under its oldest identity only. Place gates grow with the "
             "declared pose noise; without camera poses the camera's motion is estimated from the objects "
             "and from image features between frames (a warning says when it cannot be). With `memory`, the "
             "beliefs are loaded at start and every change is stored in the memory's objects, so a new run "
             "continues the same identities (`percas run --memory` fills it in).");
    spec.Reads(View::kCloud).Reads(View::kHypotheses).Reads<OrientedBox>().Writes<ObjectIdentity>();
    spec.Writes<IdentityCandidates>().Writes<IdentityAliases>();
    spec.ReadsOptional<ColorLabels>().ReadsOptional<ShapeLabel>().ReadsOptional(View::kIntrinsics);
    spec.ReadsOptional(View::kCameraPose);
    spec.Uses(Service::kMemory).Uses(Service::kClock);
    spec.Param("memory", &IdentityResolution::memory_uri_,
               "perceptual memory holding the beliefs (sqlite:PATH or mongodb://...); empty: the run's memory "
               "(percas run --memory), or this run only when it has none");
    spec.Options(&IdentityResolution::params_);
  }

  Status Open() override {
    tracker_ = std::make_unique<identity::IdentityTracker>(params_);
    store_ = memory();
    try {
      if (!memory_uri_.empty()) {
        own_memory_ = OpenMemory(memory_uri_);
        store_ = own_memory_.get();
      }
      if (!store_) return Status::Ok();
      for (const StoredObject& stored : store_->ListObjects()) {
        ObjectBelief belief;
        try {
          if (stored.document.empty()) throw TypeError("no belief");
          DecodeFeatures(stored.document.data(), stored.document.size(), belief);
        } catch (const TypeError& e) {
          return Status::Error(store_->uri() + ": object " + stored.id + ": " + e.what());
        }
        attributes_[stored.id] = stored.attributes;
        if (!stored.aliases.empty()) aliases_[stored.id] = stored.aliases;
        tracker_->Remember(std::move(belief));
      }
    } catch (const Error& e) {
      return Status::Error(std::string("parameter memory: ") + e.what());
    }
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    const PointCloud& cloud = cas.RequireCloud();
    identity::TrackerFrame frame;
    std::vector<Hypothesis*> observed;
    // Which view each pixel shows and how high each view rises, for
    // telling pieces of one object (CutOf).
    std::vector<const std::vector<int>*> views;
    std::vector<Eigen::Vector3f> ups;
    for (const auto& h : cas.hypotheses()) {
      views.push_back(&h.indices());
      ups.push_back(UpOf(h));
    }
    const identity::ViewMap view_map = identity::MapViews(cloud, views, ups);
    int k = 0;
    for (auto& h : cas.hypotheses()) {
      const int self = k++;
      if (auto o = ObservationOf(h, cloud, ups[static_cast<std::size_t>(self)], view_map.Of(self))) {
        observed.push_back(&h);
        frame.observations.push_back(std::move(*o));
      }
    }
    frame.camera_to_world = cas.camera_to_world();
    frame.cloud = &cloud;
    frame.camera = cas.intrinsics() ? cas.intrinsics() : EstimateIntrinsics(cloud);
    MeasureFeatureMotion(cas, cloud, frame);
    frame.stamp_ns = cas.stamp_ns() ? cas.stamp_ns() : Now();
    frame.frame_index = static_cast<std::int64_t>(cas.frame_index());
    frame.frame_id = cas.frame_id();
    const identity::TrackResult result = tracker_->Track(frame);

    for (const std::string& warning : result.warnings) cas.AddWarning(warning);
    for (const auto& [later, older] : result.folded) {
      // The older identity names the object from now on, with what was
      // remembered under the later one.
      std::vector<std::string>& names = aliases_[older];
      names.push_back(later);
      if (const auto it = aliases_.find(later); it != aliases_.end()) {
        names.insert(names.end(), it->second.begin(), it->second.end());
        aliases_.erase(it);
      }
      if (const auto it = attributes_.find(later); it != attributes_.end()) {
        attributes_[older] = MergeAttributes(attributes_[older], it->second);
        attributes_.erase(it);
      }
    }
    for (std::size_t i = 0; i < observed.size(); ++i) {
      const identity::TrackedObservation& t = result.observations[i];
      if (store_ && !t.fragment) {
        auto& remembered = attributes_[t.identity];
        remembered = MergeAttributes(remembered, AttributesOf(cas, *observed[i], attribute_sources()));
      }
      ObjectIdentity id;
      id.object_id = t.identity;
      cas.Annotate(*observed[i], std::move(id), static_cast<float>(t.probability));
      if (const auto it = aliases_.find(t.identity); it != aliases_.end()) {
        IdentityAliases aliases;
        aliases.object_ids = it->second;
        cas.Annotate(*observed[i], std::move(aliases));
      }
      if (!t.candidates.empty()) {
        IdentityCandidates candidates;
        double others = 0;
        for (const auto& [object, p] : t.candidates) {
          candidates.object_ids.push_back(object);
          candidates.probabilities.push_back(static_cast<float>(p));
          others += p;
        }
        candidates.new_probability = static_cast<float>(std::max(0.0, 1 - others));
        cas.Annotate(*observed[i], std::move(candidates));
      }
    }
    if (store_) {
      try {
        for (std::size_t index : result.changed) Store(tracker_->beliefs()[index]);
      } catch (const Error& e) {
        return Status::Error(store_->uri() + ": storing the belief state failed: " + e.what());
      }
    }
    return Status::Ok();
  }

 private:
  // Without a camera pose, the camera's motion since the last frame from
  // image features, for the tracker's motion estimate.
  void MeasureFeatureMotion(Cas& cas, const PointCloud& cloud, identity::TrackerFrame& frame) {
    if (frame.camera_to_world || !params_.estimate_motion || !params_.feature_motion) {
      previous_features_.reset();
      return;
    }
    identity::FeatureMotionOptions options;
    options.max_features = params_.feature_motion_keypoints;
    // OpenCV may throw on an image it cannot take: the frame goes on
    // without a feature motion (the objects' estimate, or a warning).
    try {
      identity::SceneFeatures features = identity::ExtractSceneFeatures(cloud, options, frame.camera);
      if (previous_features_) {
        const identity::FeatureMotion motion = identity::EstimateFeatureMotion(*previous_features_, features, options);
        if (motion.ok) {
          frame.sensor_motion = motion.current_to_previous;
          frame.sensor_motion_rms = motion.rms;
        }
      }
      previous_features_ = std::move(features);
    } catch (const std::exception& e) {
      previous_features_.reset();
      cas.AddWarning(std::string("image features for the camera's motion failed: ") + e.what());
    }
  }

  // The sensor-frame view of a hypothesis; the tracker moves it into the
  // beliefs' frame.
  // The box's z is the support's normal: the height is along it (zero:
  // no box).
  static Eigen::Vector3f UpOf(const Hypothesis& h) {
    const auto* box = h.Find<OrientedBox>();
    if (!box) return Eigen::Vector3f::Zero();
    const Eigen::Quaternionf q(box->orientation.w(), box->orientation.x(), box->orientation.y(), box->orientation.z());
    return q.norm() > 0.5f ? Eigen::Vector3f(q.normalized().toRotationMatrix().col(2)) : Eigen::Vector3f::Zero();
  }

  static std::optional<Observation> ObservationOf(const Hypothesis& h, const PointCloud& cloud, const Eigen::Vector3f& up,
                                                  const identity::FrameViews& others) {
    const auto* box = h.Find<OrientedBox>();
    if (!box || !box->position.allFinite() || box->extent.minCoeff() <= 0) return std::nullopt;
    Observation o;
    o.position = box->position.cast<double>();
    o.points = h.indices().size();
    const identity::ViewCut cut = identity::CutOf(cloud, h.indices(), up, {}, others);
    o.truncated = cut.truncated;
    o.occluded = cut.occluded;
    o.top_cut = cut.top_cut;
    const float side_x = box->extent.x(), side_y = box->extent.y();
    o.extent = Eigen::Vector3d(std::max(side_x, side_y), std::min(side_x, side_y), box->extent.z());
    o.orientation = box->orientation.cast<double>();
    if (const auto* colors = h.Find<ColorLabels>()) {
      o.colors = colors->colors;
      // Hue × saturation only: brightness changes with the viewpoint's shading.
      const auto& hist = colors->hsv_histogram;
      if (hist.dtype() == ScalarType::kFloat32 && hist.shape().size() == 3) {
        const auto* values = hist.data<float>();
        const std::size_t hues = static_cast<std::size_t>(hist.shape()[0]), sats = static_cast<std::size_t>(hist.shape()[1]),
                          vals = static_cast<std::size_t>(hist.shape()[2]);
        o.color_histogram.assign(hues * sats, 0.0f);
        for (std::size_t i = 0; i < hues * sats; ++i) {
          for (std::size_t v = 0; v < vals; ++v) o.color_histogram[i] += values[i * vals + v];
        }
      }
    }
    if (const auto shape = h.FindAnnotation<ShapeLabel>()) {
      o.shape = shape.value->shape;
      o.shape_confidence = shape.confidence;
    }
    return o;
  }

  void Store(ObjectBelief belief) {  // a copy: EncodeFeatures visits it mutably
    StoredObject stored;
    stored.id = belief.identity;
    stored.state = std::string(EnumName(belief.state));
    stored.first_seen_ns = belief.first_seen_ns;
    stored.last_seen_ns = belief.last_seen_ns;
    stored.pose.frame = std::string(EnumName(belief.frame));
    stored.pose.position = belief.position;
    stored.pose.orientation = belief.orientation;
    stored.pose.extent = belief.extent;
    if (const auto it = attributes_.find(belief.identity); it != attributes_.end()) stored.attributes = it->second;
    // Storing it removes the object documents of its former identities.
    if (const auto it = aliases_.find(belief.identity); it != aliases_.end()) stored.aliases = it->second;
    // What others added to the belief (a worker's asynchronous step: its
    // model) stays, for the keys this run does not see. The store merges
    // it on its writing thread: a read here would stall the frame on a
    // server (68 ms a frame on the MongoDB test server).
    stored.keep_other_attributes = true;
    stored.document = EncodeFeatures(belief);
    // The run's memory takes it on its writer thread; a memory of our own
    // (the memory parameter) is written here.
    if (own_memory_) {
      own_memory_->PutObject(stored);
    } else {
      PutObject(stored);
    }
  }

  std::string memory_uri_;
  identity::ResolverParams params_;
  std::unique_ptr<identity::IdentityTracker> tracker_;
  std::optional<identity::SceneFeatures> previous_features_;  // the last frame's, without a pose
  std::unique_ptr<PerceptualMemory> own_memory_;  // opened for the memory parameter
  PerceptualMemory* store_ = nullptr;             // the beliefs' memory: own_memory_ or the run's
  // Each identity's queryable attributes, as last seen (with provenance).
  std::map<std::string, std::vector<ObjectAttribute>> attributes_;
  // The identities each object was known by before late merges found them to be it.
  std::map<std::string, std::vector<std::string>> aliases_;
};

PERCAS_REGISTER_ANNOTATOR(IdentityResolution, "IdentityResolution");

}  // namespace percas::annotators
