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
    spec.Param("memory", &IdentityResolution::memory_uri_,
               "perceptual memory holding the beliefs (sqlite:PATH or mongodb://...); empty: this run only");
    spec.Param("position_weight", &IdentityResolution::position_weight_, "weight of the position distance").Range(0, 1);
    spec.Param("color_weight", &IdentityResolution::color_weight_, "weight of the colour-histogram distance")
        .Range(0, 1);
    spec.Param("size_weight", &IdentityResolution::size_weight_, "weight of the box-size distance").Range(0, 1);
    spec.Param("shape_weight", &IdentityResolution::shape_weight_, "weight of the shape-class distance")
        .Range(0, 1);
    spec.Param("position_gate", &IdentityResolution::position_gate_,
               "metres within which an object counts as in its place (and which normalises the position distance)")
        .Range(0.01, 5);
    spec.Param("size_scale", &IdentityResolution::size_scale_,
               "mean relative side difference that costs the full size distance")
        .Range(0.01, 10);
    spec.Param("appearance_gate", &IdentityResolution::appearance_gate_,
               "appearance distance above which two views are never one object")
        .Range(0, 1);
    spec.Param("moved_appearance_gate", &IdentityResolution::moved_appearance_gate_,
               "appearance distance within which an object away from its place, whose place was seen empty, "
               "keeps its identity")
        .Range(0, 1);
    spec.Param("move_weight", &IdentityResolution::move_weight_,
               "added to a moved match at move_scale metres and beyond (prefers short moves among look-alikes)")
        .Range(0, 1);
    spec.Param("move_scale", &IdentityResolution::move_scale_, "metres of a move that cost the full move_weight")
        .Range(0.01, 100);
    spec.Param("return_penalty", &IdentityResolution::return_penalty_,
               "added to matching a gone object in its old place")
        .Range(0, 10);
    spec.Param("new_object_cost", &IdentityResolution::new_object_cost_,
               "cost of explaining a hypothesis as a new object")
        .Range(0, 10);
    spec.Param("not_seen_cost", &IdentityResolution::not_seen_cost_,
               "cost of a remembered object not being seen this frame")
        .Range(0, 10);
  }

  Status Open() override {
    params_.position_weight = position_weight_;
    params_.color_weight = color_weight_;
    params_.size_weight = size_weight_;
    params_.shape_weight = shape_weight_;
    params_.position_gate = position_gate_;
    params_.size_scale = size_scale_;
    params_.appearance_gate = appearance_gate_;
    params_.moved_appearance_gate = moved_appearance_gate_;
    params_.move_weight = move_weight_;
    params_.move_scale = move_scale_;
    params_.return_penalty = return_penalty_;
    params_.new_object_cost = new_object_cost_;
    params_.not_seen_cost = not_seen_cost_;
    beliefs_.clear();
    if (memory_uri_.empty()) return Status::Ok();
    try {
      memory_ = OpenMemory(memory_uri_);
      for (const StoredObject& stored : memory_->ListObjects()) {
        ObjectBelief belief;
        try {
          if (stored.document.empty()) throw TypeError("no belief");
          DecodeFeatures(stored.document.data(), stored.document.size(), belief);
        } catch (const TypeError& e) {
          return Status::Error(memory_->uri() + ": object " + stored.id + ": " + e.what());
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

    const std::int64_t stamp = cas.stamp_ns() ? cas.stamp_ns() : NowNs();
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
    if (memory_) {
      try {
        for (std::size_t index : touched) Store(beliefs_[index]);
      } catch (const Error& e) {
        return Status::Error(memory_->uri() + ": storing the belief state failed: " + e.what());
      }
    }
    return Status::Ok();
  }

 private:
  static std::int64_t NowNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
  }

  // Identities unique across runs and robots: creation second + 32 random bits.
  std::string NewIdentity() {
    if (!rng_) rng_ = std::make_unique<std::mt19937_64>(std::random_device{}());
    char text[32];
    std::snprintf(text, sizeof text, "obj-%08llx-%08llx",
                  static_cast<unsigned long long>(NowNs() / 1000000000) & 0xffffffffULL,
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
    for (const auto& a : h.annotations()) {
      if (const auto* shape = dynamic_cast<const ShapeLabel*>(a.value.get())) {
        o.shape = shape->shape;
        o.shape_confidence = a.confidence;
      }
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
    memory_->PutObject(stored);
  }

  std::string memory_uri_;
  double position_weight_ = 0.4;
  double color_weight_ = 0.3;
  double size_weight_ = 0.2;
  double shape_weight_ = 0.1;
  double position_gate_ = 0.12;
  double size_scale_ = 0.75;
  double appearance_gate_ = 0.5;
  double moved_appearance_gate_ = 0.2;
  double move_weight_ = 0.05;
  double move_scale_ = 1.5;
  double return_penalty_ = 0.25;
  double new_object_cost_ = 0.5;
  double not_seen_cost_ = 0.1;
  identity::ResolverParams params_;
  std::vector<ObjectBelief> beliefs_;
  std::unique_ptr<PerceptualMemory> memory_;
  std::unique_ptr<std::mt19937_64> rng_;
};

PERCAS_REGISTER_ANNOTATOR(IdentityResolution, "IdentityResolution");

}  // namespace percas::annotators
