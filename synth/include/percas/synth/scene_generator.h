#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "percas/cas/camera_intrinsics.h"
#include "percas/cas/image.h"
#include "percas/cas/point_cloud.h"
#include "percas/synth/model_objects.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/shape_label.h"
#include "percas/typesystem/size_label.h"

namespace percas {
class Cas;
}

namespace percas::synth {

// One object standing on the table. World frame: z up, metres.
struct ObjectSpec {
  std::string id;             // "o0", "o1", ...
  ShapeName shape = ShapeName::kBox;  // box, cylinder, sphere or flat
  ColorName color = ColorName::kRed;
  // box / flat: side lengths x, y, z (z = height / thickness);
  // cylinder: diameter, diameter, height; sphere: diameter × 3.
  Eigen::Vector3d dimensions = Eigen::Vector3d(0.1, 0.1, 0.1);
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // footprint centre on the table, world x y
  double yaw = 0;                                       // rotation about world z, radians
  // Height of the object's base above the table top: 0 stands on the
  // table, an object stacked on a box stands at the box's height.
  double base_height = 0;
  // A printed band of another colour around the object's middle (from 35 %
  // to 65 % of its height): a can's label, a stripe across a box. One
  // object with print on it, not two objects.
  std::optional<ColorName> band_color;
};

struct TableSpec {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // world x y
  Eigen::Vector2d size = Eigen::Vector2d(1.2, 0.8);  // x, y extent
  double height = 0.75;                              // top surface, above the floor at z = 0
  double thickness = 0.04;
};

struct NoiseSpec {
  bool enabled = true;
  double dropout = 0.005;           // fraction of pixels without depth, at random
  double grazing_cos = 0.12;        // no depth where |cos(incidence)| is below this
  double color_noise = 3.0;         // std dev of per-channel colour noise
};

struct SceneSpec {
  std::uint64_t seed = 0;
  CameraIntrinsics intrinsics;       // default: Kinect-like 640×480
  Eigen::Isometry3d camera_to_world = Eigen::Isometry3d::Identity();
  TableSpec table;
  std::vector<ObjectSpec> objects;
  std::vector<ModelObjectSpec> models;  // meshes, after the objects in the label image
  NoiseSpec noise;
};

struct GeneratorOptions {
  int width = 640;
  int height = 480;
  int min_objects = 2;
  int max_objects = 6;
  bool include_flat = true;
};

// What the renderer knows about each object in a frame.
struct ObjectTruth {
  ObjectSpec spec;
  SizeName size = SizeName::kSmall;  // by bounding-box volume: < 0.5 L, 0.5-3 L, > 3 L
  double box_volume_litres = 0;
  Eigen::Vector3d center_world = Eigen::Vector3d::Zero();   // bounding-box centre
  Eigen::Vector3d center_camera = Eigen::Vector3d::Zero();
  Eigen::Vector3d visible_centroid_camera = Eigen::Vector3d::Zero();  // mean of visible points
  std::int64_t visible_points = 0;
  std::uint16_t label = 0;  // value in the label image
};

// What the renderer knows about each model object in a frame.
struct ModelTruth {
  ModelObjectSpec spec;
  Eigen::Isometry3d model_to_camera = Eigen::Isometry3d::Identity();
  std::uint16_t label = 0;
  std::int64_t visible_points = 0;     // pixels with depth showing it
  std::int64_t silhouette_pixels = 0;  // pixels it would cover with nothing in front
  // visible_points / silhouette_pixels: 1 unoccluded (less the sensor's
  // missing pixels), lower when other objects hide it.
  double visible_fraction = 0;
};

struct RenderedFrame {
  SceneSpec spec;
  PointCloud cloud;  // organized, coloured, camera frame
  Image color;       // RGB8
  Image depth;       // Mono16, millimetres
  Image labels;      // Mono16: 0 nothing, 1 floor, 2 table, 100 + k object k
  std::vector<ObjectTruth> objects;
  std::vector<ModelTruth> models;
};

inline constexpr std::uint16_t kFloorLabel = 1;
inline constexpr std::uint16_t kTableLabel = 2;
inline constexpr std::uint16_t kFirstObjectLabel = 100;

// A Kinect-like pinhole camera (fx = fy = 525 at 640×480, scaled).
CameraIntrinsics KinectIntrinsics(int width, int height);

// A random tabletop scene: table, 2-6 non-overlapping objects with named
// colours, and a camera looking at the table from a random side.
// Reproducible: the same seed gives the same scene on every machine.
SceneSpec RandomScene(std::uint64_t seed, const GeneratorOptions& options = {});

struct ClutterSceneOptions {
  int width = 640;
  int height = 480;
  int min_groups = 1, max_groups = 3;  // touching or stacked pairs per scene
  double max_gap = 0.002;              // between touching objects, metres
  // Share of pairs where one object carries a printed band (ObjectSpec::
  // band_color) in a colour neither object has. 0 draws no extra random
  // numbers, so scenes stay what they were.
  double printed_share = 0;
};

// Scenes of what merges objects on real tables: pairs of objects of
// different colours that touch (0 to max_gap apart: two boxes, a box and a
// can, two cans) or stand stacked (a box or a can on a box), each pair away
// from the others, and the camera on a random side.
SceneSpec RandomClutterScene(std::uint64_t seed, const ClutterSceneOptions& options = {});

struct ModelSceneOptions {
  int width = 640;
  int height = 480;
  int min_models = 1, max_models = 3;            // model objects per scene
  int min_distractors = 1, max_distractors = 4;  // primitive objects (boxes, cylinders, spheres) among them
};

// A tabletop scene with model objects from `catalogue` resting on random
// faces at random yaw, distractors between them, and the camera on a random
// side: partial views, and occlusion where objects stand behind each other.
SceneSpec RandomModelScene(std::uint64_t seed, const std::vector<CatalogueModel>& catalogue,
                           const ModelSceneOptions& options = {});

struct SequenceOptions {
  int width = 640;
  int height = 480;
  int frames = 60;
  int initial_objects = 6;
  int max_objects = 11;         // distinct objects over the whole sequence
  int event_every = 8;          // frames between changes (0: a static scene)
  double orbit = 2.0;           // camera yaw travelled over the sequence, radians
  // Added objects copying the shape, colour and size of one in view (a
  // look-alike pair that only position and history tell apart).
  double look_alike_share = 0.4;
  bool include_flat = false;
  // The camera looks at a point wandering this far (metres) around the
  // table's centre, so parts of the table, and the places of objects on
  // them, leave the view for a while.
  double look_around = 0.45;
  // Share of moves that take an object whose place is out of view at that
  // frame (when there is one): nobody sees its old place empty.
  double hidden_move_share = 0.5;
  // Events cycle moved, added, removed, returned: a returned object is one
  // taken away earlier, put back anywhere on the table.
  bool returns = true;
  // The camera poses given to percas (Sequence::reported_poses): the true
  // ones with independent Gaussian noise per frame (per axis, translation
  // in millimetres and rotation in degrees), or none.
  double pose_noise_mm = 0;
  double pose_noise_deg = 0;
  bool poses = true;
};

// What happened to an object at a frame: "added", "removed", "moved" or
// "returned".
struct SequenceEvent {
  int frame = 0;
  std::string kind;
  std::string object;
  bool place_in_view = true;  // moved: the object's old place was in view at that frame
};

// A camera orbiting one table while objects are added, taken away, moved
// and put back; object ids ("o0", "o1", ...) are the ground-truth
// identities, the same in every frame an object is on the table.
struct Sequence {
  std::vector<SceneSpec> frames;  // rendered with the true camera poses
  // Per frame, the camera pose a robot's localisation reports (noisy), or
  // none when SequenceOptions::poses is false.
  std::vector<std::optional<Eigen::Isometry3d>> reported_poses;
  std::vector<SequenceEvent> events;
};
Sequence RandomSequence(std::uint64_t seed, const SequenceOptions& options = {});
std::string SequenceJson(const Sequence& sequence);  // sequence.json: frame count and events

// Ray-casts the scene with shading, Kinect-like depth noise (σ growing with
// the square of depth), millimetre quantisation and missing pixels.
RenderedFrame Render(const SceneSpec& spec);

// The label most of the given cloud indices carry in a label image, and how
// many carry it: which rendered object a hypothesis shows.
struct MajorityLabel {
  std::uint16_t label = 0;
  std::int64_t count = 0;
};
MajorityLabel MajorityLabelOf(const Image& labels, const std::vector<int>& indices);

// Per object of the frame (frame.objects' order): the best mask IoU any of
// the CAS's hypotheses has with the object's valid points.
std::vector<double> BestHypothesisIou(const Cas& cas, const RenderedFrame& frame);

// How many hypotheses of at least min_points lie mostly (more than half of
// their points) on the object with this label: 2 or more means it was split.
int HypothesesMostlyOn(const Cas& cas, const RenderedFrame& frame, std::uint16_t label, std::size_t min_points = 0);

// Whether a world point is in front of the frame's camera and inside its image.
bool InView(const SceneSpec& frame, const Eigen::Vector3d& world_point);

// Whether the object (or the place it would stand in) is in plain view:
// wholly inside the image and not behind another of the frame's objects.
bool InPlainView(const SceneSpec& frame, const ObjectSpec& o);

// Radius of the circle about the object's footprint on the table, metres.
double FootprintRadius(const ObjectSpec& o);

// Same shape, colour, size and print: only position and history tell them apart.
bool LookAlike(const ObjectSpec& a, const ObjectSpec& b);

// Writes `frame` under `dir` as stem: pcd/<stem>.pcd, rgbd/{rgb,depth}/<stem>.png,
// rgbd/camera.yaml, labels/<stem>.png, truth/<stem>.json,
// semantic_maps/<stem>.yaml, and appends the
// camera pose to pcd/poses.txt and rgbd/poses.txt. Throws IoError.
void WriteFrame(const std::string& dir, const std::string& stem, const RenderedFrame& frame);
// The same, appending `reported_pose` (a noisy one, say) to the poses
// files instead of the true pose, or nothing when it is empty.
void WriteFrame(const std::string& dir, const std::string& stem, const RenderedFrame& frame,
                const std::optional<Eigen::Isometry3d>& reported_pose);

// A semantic map of the frame's world (semantic_maps/<stem>.yaml): the
// table as a region reaching 0.4 m above its top, and the floor.
std::string SemanticMapYaml(const RenderedFrame& frame);

// The ground truth of a frame as JSON (the truth/<stem>.json contents).
std::string TruthJson(const RenderedFrame& frame);

}  // namespace percas::synth
