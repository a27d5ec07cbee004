#include <chrono>
#include <cstdio>
#include <memory>
#include <random>

#include "identity_resolver.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/memory/scene_codec.h"
#include "percas/plugin.h"
#include "percas/typesystem/color_labels.h"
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
             "or gone, by looking at each unseen object's place in the depth data. With `memory`, the "
             "beliefs are loaded at start and every change is stored in the memory's objects, so a new "
             "run continues the same identities (`percas run --memory` fills it in).");
    spec.Reads(View::kCloud).Reads(View::kHypotheses).Reads<OrientedBox>().Writes<ObjectIdentity>();
    spec.ReadsOptional<ColorLabels>().ReadsOptional<ShapeLabel>().ReadsOptional(View::kIntrinsics);
    spec.Uses(Service::kMemory).Uses(Service::kClock);
    spec.Param("memory", &IdentityResolution::memory_uri_,
               "perceptual memory holding the beliefs (sqlite:PATH or mongodb://...); empty: the run's memory "
               "(percas run --memory), or this run only when it has none");
    spec.Options(&IdentityResolution::params_);
  }

  Status Open() override {
    beliefs_.clear();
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
        beliefs_.push_back(std::move(belief));
      }
    } catch (const Error& e) {
      return Status::Error(std::string("parameter memory: ") + e.what());
    }
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    const PointCloud& cloud = cas.RequireCloud();
    const bool world = cas.camera_to_world().has_value();
    const Eigen::Isometry3d to_beliefs = world ? *cas.camera_to_world() : Eigen::Isometry3d::Identity();
    const PositionFrame frame = world ? PositionFrame::kWorld : PositionFrame::kSensor;

    std::vector<Hypothesis*> observed;
    std::vector<Observation> observations;
    for (auto& h : cas.hypotheses()) {
      if (auto o = ObservationOf(h, to_beliefs, frame)) {
        observed.push_back(&h);
        observations.push_back(std::move(*o));
      }
    }
    const std::optional<CameraIntrinsics> camera =
        cas.intrinsics() ? cas.intrinsics() : identity::EstimateIntrinsics(cloud);
    const Eigen::Isometry3d to_camera = to_beliefs.inverse();
    // Beliefs in another frame (an earlier run without poses) are neither
    // matched (MatchCost) nor looked for here.
    const std::size_t remembered = beliefs_.size();
    std::vector<identity::PlaceView> views(remembered, identity::PlaceView::kUnknown);
    std::vector<bool> empty(remembered, false);
    for (std::size_t j = 0; j < remembered; ++j) {
      const ObjectBelief& b = beliefs_[j];
      if (!camera || b.frame != frame || b.state == ObjectState::kGone) continue;
      views[j] = identity::CheckPlace(cloud, *camera, to_camera, b.position, b.extent);
      empty[j] = views[j] == identity::PlaceView::kEmpty;
    }
    const identity::Resolution resolution = identity::Resolve(observations, beliefs_, empty, params_);

    const std::int64_t stamp = cas.stamp_ns() ? cas.stamp_ns() : Now();
    std::vector<bool> seen(remembered, false);
    std::vector<std::size_t> touched;
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const int match = resolution.belief_of[i];
      std::size_t index;
      if (match >= 0) {
        index = static_cast<std::size_t>(match);
        seen[index] = true;
      } else {
        ObjectBelief fresh;
        fresh.identity = NewIdentity();
        fresh.frame = frame;
        beliefs_.push_back(std::move(fresh));
        index = beliefs_.size() - 1;
      }
      identity::Observe(beliefs_[index], observations[i], stamp, static_cast<std::int64_t>(cas.frame_index()),
                        cas.frame_id());
      touched.push_back(index);
      ObjectIdentity id;
      id.object_id = beliefs_[index].identity;
      cas.Annotate(*observed[i], std::move(id), static_cast<float>(resolution.probability[i]));
    }
    for (std::size_t k = 0; k < remembered; ++k) {
      ObjectBelief& b = beliefs_[k];
      if (seen[k] || b.frame != frame) continue;
      const ObjectState before = b.state;
      if (views[k] == identity::PlaceView::kEmpty) {
        b.state = ObjectState::kGone;
      } else if (b.state == ObjectState::kPresent) {
        b.state = ObjectState::kOccluded;
      }
      if (b.state != before) touched.push_back(k);
    }
    if (store_) {
      try {
        for (std::size_t index : touched) Store(beliefs_[index]);
      } catch (const Error& e) {
        return Status::Error(store_->uri() + ": storing the belief state failed: " + e.what());
      }
    }
    return Status::Ok();
  }

 private:
  // Identities unique across runs and robots: creation second + 32 random bits.
  std::string NewIdentity() {
    if (!rng_) rng_ = std::make_unique<std::mt19937_64>(std::random_device{}());
    char text[32];
    std::snprintf(text, sizeof text, "obj-%08llx-%08llx",
                  static_cast<unsigned long long>(Now() / 1000000000) & 0xffffffffULL,
                  static_cast<unsigned long long>((*rng_)()) & 0xffffffffULL);
    return text;
  }

  static std::optional<Observation> ObservationOf(const Hypothesis& h, const Eigen::Isometry3d& to_beliefs,
                                                 PositionFrame frame) {
    const auto* box = h.Find<OrientedBox>();
    if (!box || !box->position.allFinite() || box->extent.minCoeff() <= 0) return std::nullopt;
    Observation o;
    o.frame = frame;
    o.position = to_beliefs * box->position.cast<double>();
    const float side_x = box->extent.x(), side_y = box->extent.y();
    o.extent = Eigen::Vector3d(std::max(side_x, side_y), std::min(side_x, side_y), box->extent.z());
    const Eigen::Quaterniond q(box->orientation.w(), box->orientation.x(), box->orientation.y(), box->orientation.z());
    const Eigen::Quaterniond qw(to_beliefs.rotation() * q.normalized().toRotationMatrix());
    o.orientation = Eigen::Vector4d(qw.x(), qw.y(), qw.z(), qw.w());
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

  void Store(ObjectBelief& belief) {
    StoredObject stored;
    stored.id = belief.identity;
    stored.state = std::string(EnumName(belief.state));
    stored.first_seen_ns = belief.first_seen_ns;
    stored.last_seen_ns = belief.last_seen_ns;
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
  std::vector<ObjectBelief> beliefs_;
  std::unique_ptr<PerceptualMemory> own_memory_;  // opened for the memory parameter
  PerceptualMemory* store_ = nullptr;             // the beliefs' memory: own_memory_ or the run's
  std::unique_ptr<std::mt19937_64> rng_;
};

PERCAS_REGISTER_ANNOTATOR(IdentityResolution, "IdentityResolution");

}  // namespace percas::annotators
