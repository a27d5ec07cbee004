// Writes the seed corpora of every fuzz target from inputs percas itself
// makes (no copied files): `percas_fuzz_seeds OUT_DIR` fills
// OUT_DIR/<target>/ for pcd, rgbd, pipeline, semantic_map, scene_import, frame_json,
// obj, model_library and attribute_blob.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "memory/attribute_blob.h"
#include "percas/frame_json.h"
#include "psorr/model_io.h"
#include "percas/cas/cas.h"
#include "percas/cas/depth_cloud.h"
#include "percas/io/image_io.h"
#include "percas/io/obj_io.h"
#include "percas/io/pcd_io.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/memory/scene_codec.h"
#include "percas/registry.h"
#include "percas/typesystem.h"

namespace fs = std::filesystem;
using namespace percas;

namespace {

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void Write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

// A small organized frame: a tilted plane with a box-shaped bump, colours,
// a few NaN holes.
PointCloud SmallCloud(int width, int height, bool colors) {
  PointCloud cloud(width, height);
  if (colors) cloud.EnableColors();
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      const float bump = (u > width / 3 && u < width / 2 && v > height / 3) ? -0.05f : 0.0f;
      cloud.positions()[i] = (i % 17 == 5) ? Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN())
                                            : Eigen::Vector3f(0.01f * u - 0.1f, 0.01f * v - 0.05f, 0.8f + 0.002f * v + bump);
      if (colors) cloud.colors()[i] = {static_cast<std::uint8_t>(20 * u), static_cast<std::uint8_t>(30 * v), 200};
    }
  }
  return cloud;
}

void PcdSeeds(const fs::path& out) {
  const std::string scratch = fuzz::ScratchDir() + "/seed.pcd";
  int n = 0;
  for (const bool colors : {true, false}) {
    for (const PcdEncoding e : {PcdEncoding::kAscii, PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
      for (const auto& [w, h] : {std::pair{8, 6}, std::pair{24, 1}}) {
        WritePcd(scratch, SmallCloud(w, h, colors), e);
        Write(out / ("cloud" + std::to_string(n++) + ".pcd"), ReadAll(scratch));
      }
    }
  }
  // Layouts percas's direct reader hands to PCL: other fields, other types,
  // counts above one, a viewpoint.
  Write(out / "pcl_layout_ascii.pcd",
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity label\n"
        "SIZE 4 4 4 4 4\nTYPE F F F F U\nCOUNT 1 1 1 1 1\nWIDTH 3\nHEIGHT 1\n"
        "VIEWPOINT 0.1 0.2 0.3 1 0 0 0\nPOINTS 3\nDATA ascii\n0 0 1 0.5 1\n0.1 0 1 0.25 2\nnan nan nan 0 0\n");
  Write(out / "pcl_layout_double.pcd",
        "VERSION 0.7\nFIELDS x y z normal_x normal_y normal_z\nSIZE 8 8 8 4 4 4\nTYPE F F F F F F\n"
        "COUNT 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n"
        "0 0 1 0 0 -1\n0.5 0.5 1.5 0 0 -1\n");
  Write(out / "histogram.pcd",
        "VERSION .7\nFIELDS x y z fpfh\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 3\nWIDTH 2\nHEIGHT 1\n"
        "POINTS 2\nDATA ascii\n0 0 1 1 2 3\n1 1 1 4 5 6\n");
}

std::string Png(const Image& image, const std::string& name) {
  const std::string path = fuzz::ScratchDir() + "/" + name;
  WriteImage(path, image);
  return ReadAll(path);
}

void RgbdSeeds(const fs::path& out) {
  const int w = 8, h = 6;
  Image color(w, h, PixelFormat::kRgb8), depth(w, h, PixelFormat::kMono16);
  for (int i = 0; i < w * h; ++i) {
    color.data()[3 * i] = static_cast<std::uint8_t>(10 * i);
    color.data()[3 * i + 1] = 128;
    color.data()[3 * i + 2] = static_cast<std::uint8_t>(255 - 5 * i);
    const std::uint16_t d = i % 11 == 3 ? 0 : static_cast<std::uint16_t>(800 + 3 * i);
    std::memcpy(depth.data() + 2 * i, &d, 2);
  }
  const std::string camera = "width: 8\nheight: 6\nfx: 5.25\nfy: 5.25\ncx: 3.5\ncy: 2.5\ndepth_scale: 0.001\n";
  const std::string c = Png(color, "seed_color.png"), d = Png(depth, "seed_depth.png");
  Write(out / "frame.rgbd", fuzz::JoinParts({c, d, camera, ""}));
  Write(out / "frame_posed.rgbd", fuzz::JoinParts({c, d, camera, "# stem tx ty tz qx qy qz qw\n0 0.5 0 1.2 0 0 0.7071068 0.7071068\n"}));
  Write(out / "frame_ordered_poses.rgbd",
        fuzz::JoinParts({c, d, "width: 8\nheight: 6\nfx: 5\nfy: 5\ncx: 4\ncy: 3\n", "1 2 3 0 0 0 1\n"}));
}

void PipelineSeeds(const fs::path& out, const fs::path& source_dir) {
  for (const auto& e : fs::directory_iterator(source_dir / "pipelines")) {
    if (e.path().extension() == ".yaml") Write(out / e.path().filename(), ReadAll(e.path()));
  }
  Write(out / "extends.yaml",
        "name: edited\nextends: tabletop\nsteps:\n  - name: clusters\n    params: {min_points: 200}\n"
        "  - name: extra_counter\n    annotator: PointCounter\n    after: clusters\n  - name: colors\n    remove: true\n");
}

void SemanticMapSeeds(const fs::path& out) {
  Write(out / "kitchen.yaml",
        "regions:\n  - name: kitchen\n    center: [0, 0, 1]\n    size: [10, 10, 2]\n  - name: counter\n"
        "    center: [2, 0, 1.1]\n    size: [2, 0.6, 0.4]\n    yaw: 1.5707963267948966\n");
  Write(out / "one.yaml", "regions:\n  - {name: table, center: [0.5, 0, 0.7], size: [1.2, 0.8, 0.3]}\n");
  // The objects a map expects in its regions (queries' expectations).
  Write(out / "expected.yaml",
        "regions:\n  - {name: table, center: [0.5, 0, 0.7], size: [1.2, 0.8, 0.3]}\n"
        "  - {name: shelf, center: [-1, 2, 1.5], size: [0.6, 0.3, 0.4]}\nexpected:\n"
        "  - name: mug\n    region: table\n    where: {color: red, shape: cylinder}\n"
        "  - {region: shelf, where: {shape: box}}\n");
}

// Lines of percas run: a plane, two objects with boxes, colours, shapes and
// an identity, one referring to the plane; and a dropped frame.
void FrameJsonSeeds(const fs::path& out) {
  Cas cas;
  cas.cloud() = PointCloud(8, 6);
  cas.set_source("fuzz/frame0.pcd");
  cas.set_producer("planes");
  Plane plane;
  plane.coefficients = Eigen::Vector4f(0, -1, 0, 0.5f);
  plane.hull = {{-0.2f, 0.1f, 1}, {0.2f, 0.1f, 1}, {0, 0.1f, 1.4f}};
  plane.role = PlaneRole::kSupport;
  cas.Annotate(plane);
  const FsRef plane_ref = cas.LastAnnotationRef();
  cas.set_producer("objects");
  Hypothesis& mug = cas.AddHypothesis({0, 1, 8, 9}, Roi{0, 0, 2, 2});
  cas.AddHypothesis({20, 21, 28}, Roi{4, 2, 2, 2});
  OrientedBox box;
  box.extent = Eigen::Vector3f(0.08f, 0.1f, 0.08f);
  box.supporting_plane = plane_ref;
  cas.Annotate(mug, box, 0.9f);
  ColorLabels colors;
  colors.colors = {ColorName::kRed};
  colors.ratios = {1.0f};
  cas.Annotate(mug, colors);
  ShapeLabel shape;
  shape.shape = ShapeName::kCylinder;
  cas.Annotate(mug, shape, 0.8f);
  ObjectIdentity identity;
  identity.object_id = "obj-0001";
  cas.Annotate(mug, identity);
  FrameResult result;
  result.total_ms = 12.5;
  result.timings = {{"planes", 4.0}, {"objects", 8.5}};
  Write(out / "objects.jsonl", FrameToJsonLine(cas, result));
  Cas empty;
  empty.set_source("fuzz/frame1.pcd");
  FrameResult dropped;
  dropped.dropped = true;
  dropped.dropped_by = "planes";
  dropped.drop_reason = "no plane";
  Write(out / "dropped.jsonl", FrameToJsonLine(empty, dropped));
}

void SceneImportSeeds(const fs::path& out) {
  Cas cas;
  cas.set_source("fuzz/frame0.pcd");
  cas.set_frame_id("frame0");
  cas.set_stamp_ns(1700000000000000000);
  CameraIntrinsics k;
  k.width = 8;
  k.height = 6;
  k.fx = k.fy = 5.25;
  k.cx = 3.5;
  k.cy = 2.5;
  cas.intrinsics() = k;
  cas.cloud() = SmallCloud(8, 6, true);
  cas.color() = Image(8, 6, PixelFormat::kRgb8);
  cas.camera_to_world() = Eigen::Isometry3d(Eigen::Translation3d(0.1, 0.2, 1.0));
  Hypothesis& h = cas.AddHypothesis({1, 2, 3, 9, 10, 11}, Roi{1, 0, 3, 2});
  ColorLabels labels;
  labels.colors = {ColorName::kRed, ColorName::kWhite};
  labels.ratios = {0.75f, 0.25f};
  cas.Annotate(h, labels, 0.9f);
  Plane plane;
  plane.coefficients = Eigen::Vector4f(0, 0, -1, 0.8f);
  plane.inlier_count = 30;
  plane.hull = {{0, 0, 0.8f}, {0.1f, 0, 0.8f}, {0, 0.1f, 0.8f}};
  plane.role = PlaneRole::kSupport;
  cas.Annotate(plane);
  SceneInfo info;
  info.id = "65a1b2c3d4e5f60718293a4b";
  info.pipeline = "tabletop";
  info.pipeline_file = "pipelines/tabletop.yaml";
  info.timings = {{"normals", 1.5}, {"planes", 2.25}};
  auto with_collection = [](char c, const std::vector<std::uint8_t>& doc) {
    std::string s(1, c);
    s.append(doc.begin(), doc.end());
    return s;
  };
  Write(out / "scene.bin", with_collection(0, EncodeScene(cas, info)));
  SceneCodecOptions png;
  png.png_images = true;
  png.store_normals = true;
  cas.cloud()->EnableNormals();
  Write(out / "scene_png.bin", with_collection(0, EncodeScene(cas, info, png)));
  {
    // A layer belongs to a stored scene: what a replay adds to it.
    const std::string db = fuzz::ScratchDir() + "/seed_layer.db";
    std::filesystem::remove(db);
    const auto memory = OpenMemory("sqlite:" + db);
    const std::string id = memory->StoreScene(cas, info);
    const Registry registry;
    DecodedScene replayed = LoadScene(*memory, id, registry);
    SizeLabel size;
    size.size = SizeName::kMedium;
    size.volume_litres = 1.2;
    replayed.cas.Annotate(replayed.cas.hypotheses().front(), size, 0.8f);
    Write(out / "layer.bin", with_collection(1, EncodeSceneLayer(replayed.cas, replayed.info)));
  }
  ObjectBelief belief;
  belief.identity = "obj-00000001";
  belief.position = {0.4, 0.1, 0.75};
  belief.extent = {0.06, 0.06, 0.12};
  belief.colors = {ColorName::kRed};
  belief.sightings = 3;
  StoredObject object;
  object.id = belief.identity;
  object.state = "present";
  object.first_seen_ns = 1700000000000000000;
  object.last_seen_ns = 1700000001000000000;
  object.document = EncodeFeatures(belief);
  Write(out / "object.bin", with_collection(2, EncodeObjectDocument(object)));
}

std::string CubeObj(double edge) {
  std::ostringstream s;
  s << "# a cube of edge " << edge << " m\n";
  for (int i = 0; i < 8; ++i) s << "v " << edge * (i & 1) << ' ' << edge * ((i >> 1) & 1) << ' ' << edge * ((i >> 2) & 1) << "\n";
  s << "vn 0 0 1\nvt 0 0\n";
  s << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8//1 6/1/1\nf -1 -2 -3\n";
  return s.str();
}

void ObjSeeds(const fs::path& out) {
  Write(out / "cube.obj", CubeObj(0.08));
  Write(out / "triangle.obj", "o tri\nv 0 0 0\nv 1 0 0\nv 0 1 0\ns off\nf 1/1 2/1 3/1\n");
}

void ModelLibrarySeeds(const fs::path& out) {
  using namespace percas::annotators::psorr;
  const std::string obj = fuzz::ScratchDir() + "/seed_cube.obj";
  Write(obj, CubeObj(0.06));
  const OrientedPointSet cube = SampleObjMesh(obj, 0.01);
  Write(obj, CubeObj(0.1));
  const OrientedPointSet big = SampleObjMesh(obj, 0.02);
  const std::string library = fuzz::ScratchDir() + "/seed.psorr";
  SaveLibrary(library, {{"cube", cube}, {"big_cube", big}});
  Write(out / "library_and_mesh.bin", fuzz::JoinParts({ReadAll(library), CubeObj(0.05)}));
  SaveLibrary(library, {{"cube", cube}});
  Write(out / "library.bin", ReadAll(library));
}

// Summary rows' attribute blobs: none, one symbolic value, a numeric one
// with a long annotator name and negative frame numbers.
void AttributeBlobSeeds(const fs::path& out) {
  ObjectAttribute colour;
  colour.key = "color";
  colour.value = "red";
  colour.confidence = 0.8f;
  colour.annotator = "ColorAnnotator";
  colour.frame_index = 12;
  colour.frame_id = "frame_0012";
  colour.stamp_ns = 1'700'000'000'000'000'000LL;
  ObjectAttribute volume;
  volume.key = "volume_l";
  volume.number = 0.25;
  volume.annotator = "an annotator with a name longer than sixteen characters";
  volume.frame_index = -1;
  volume.stamp_ns = -5;
  const auto write = [&](const char* name, const std::vector<ObjectAttribute>& attributes) {
    const auto blob = EncodeAttributeBlob(attributes);
    Write(out / name, std::string(blob.begin(), blob.end()));
  };
  write("empty.bin", {});
  write("colour.bin", {colour});
  write("colour_and_volume.bin", {colour, volume, colour});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s OUT_DIR SOURCE_DIR\n", argv[0]);
    return 2;
  }
  try {
    const fs::path out = argv[1];
    PcdSeeds(out / "pcd");
    RgbdSeeds(out / "rgbd");
    PipelineSeeds(out / "pipeline", argv[2]);
    SemanticMapSeeds(out / "semantic_map");
    SceneImportSeeds(out / "scene_import");
    FrameJsonSeeds(out / "frame_json");
    ObjSeeds(out / "obj");
    ModelLibrarySeeds(out / "model_library");
    AttributeBlobSeeds(out / "attribute_blob");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "percas_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
