#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/shape_label.h"
#include "percas/types/feature_structure.h"

namespace percas {

// present: seen this frame; occluded: not seen, and its place was not
// visible (out of view, hidden, or no measurement); gone: not seen although
// its place was visible and empty.
enum class ObjectState { kPresent, kOccluded, kGone };
PERCAS_ENUM_NAMES(ObjectState, "present", "occluded", "gone")

// Which frame an object's position is in: the world frame when frames carry
// a camera pose, else the sensor frame.
enum class PositionFrame { kWorld, kSensor };
PERCAS_ENUM_NAMES(PositionFrame, "world", "sensor")

// What the perceptual memory believes about one object: stored as the
// `belief` of its object document, with native BSON only (object documents
// are replaced in place, see docs/memory.md).
struct ObjectBelief : FeatureStructureOf<ObjectBelief> {
  static constexpr std::string_view kTypeName = "percas.ObjectBelief";
  static constexpr int kTypeVersion = 2;
  static constexpr std::string_view kTypeDoc =
      "The belief state of one remembered object: its identity, state, last pose and the annotations "
      "accumulated over its sightings (identity resolution).";

  std::string identity;
  ObjectState state = ObjectState::kPresent;
  PositionFrame frame = PositionFrame::kWorld;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();
  Eigen::Vector4d orientation = Eigen::Vector4d(0, 0, 0, 1);
  std::vector<float> color_histogram;
  std::vector<ColorName> colors;
  std::vector<ShapeName> shape_names;
  std::vector<float> shape_votes;
  std::int64_t sightings = 0;
  std::int64_t tops_seen = 0;
  std::int64_t first_seen_ns = 0;
  std::int64_t last_seen_ns = 0;
  std::int64_t last_frame_index = 0;
  std::string last_frame_id;
  std::vector<std::string> recent_frames;

  void Serialize(FeatureVisitor& v) {
    v("identity", identity, "the object's stable identity");
    v("state", state, "present, occluded or gone");
    v("frame", frame, "frame of position and orientation: world (camera pose known) or sensor");
    v("position", position, "box centre at the last sighting, metres");
    v("extent", extent,
      "box sides: the larger horizontal and the smaller averaged over uncut views, the height the tallest view's "
      "(cut views only ever show less), metres");
    v("orientation", orientation, "box axes at the last sighting as a unit quaternion qx, qy, qz, qw");
    v("color_histogram", color_histogram, "HSV histogram averaged over sightings (percas.ColorLabels bins)");
    v("colors", colors, "symbolic colours of the last sighting, most frequent first");
    v("shape_names", shape_names, "shape classes voted for");
    v("shape_votes", shape_votes, "summed confidence of each shape class in shape_names");
    v("sightings", sightings, "frames the object was seen in");
    v.Added(2, "tops_seen", tops_seen,
            "sightings whose top neither the image border, something nearer nor a higher piece beside it cut (0 in "
            "version 1 documents)");
    v("first_seen_ns", first_seen_ns, "stamp of the first sighting, ns since the epoch");
    v("last_seen_ns", last_seen_ns, "stamp of the last sighting, ns since the epoch");
    v("last_frame_index", last_frame_index, "index of the last frame it was seen in");
    v("last_frame_id", last_frame_id, "id of the last frame it was seen in");
    v("recent_frames", recent_frames,
      "ids of the last frames it was seen in (at most 20; the scenes holding its identity are found by query)");
  }
};

}  // namespace percas
