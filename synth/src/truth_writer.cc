// Writing a rendered frame to disk: PCD, RGB-D PNGs, labels, truth JSON,
// semantic map and poses.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "percas/error.h"
#include "percas/io/image_io.h"
#include "percas/io/pcd_io.h"
#include "percas/synth/scene_generator.h"

namespace percas::synth {

std::string TruthJson(const RenderedFrame& frame) {
  using json = nlohmann::ordered_json;
  auto vec = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  const Eigen::Quaterniond q(frame.spec.camera_to_world.linear());
  json out;
  out["seed"] = frame.spec.seed;
  out["camera_to_world"] = {{"position", vec(frame.spec.camera_to_world.translation())},
                            {"orientation", json::array({q.x(), q.y(), q.z(), q.w()})}};
  out["table"] = {{"center", json::array({frame.spec.table.center.x(), frame.spec.table.center.y()})},
                  {"size", json::array({frame.spec.table.size.x(), frame.spec.table.size.y()})},
                  {"height", frame.spec.table.height},
                  {"label", kTableLabel}};
  json objects = json::array();
  for (const auto& o : frame.objects) {
    const Eigen::Quaterniond oq(Eigen::AngleAxisd(o.spec.yaw, Eigen::Vector3d::UnitZ()));
    objects.push_back({{"id", o.spec.id},
                       {"label", o.label},
                       {"shape", std::string(EnumName(o.spec.shape))},
                       {"color", std::string(EnumName(o.spec.color))},
                       {"size", std::string(EnumName(o.size))},
                       {"box_volume_litres", o.box_volume_litres},
                       {"dimensions", vec(o.spec.dimensions)},
                       {"pose_world", {{"position", vec(o.center_world)},
                                       {"orientation", json::array({oq.x(), oq.y(), oq.z(), oq.w()})}}},
                       {"center_camera", vec(o.center_camera)},
                       {"visible_centroid_camera", vec(o.visible_centroid_camera)},
                       {"visible_points", o.visible_points}});
    if (o.spec.band_color) objects.back()["band_color"] = std::string(EnumName(*o.spec.band_color));
  }
  out["objects"] = std::move(objects);
  json models = json::array();
  const auto pose = [&](const Eigen::Isometry3d& p) {
    const Eigen::Quaterniond pq(p.linear());
    return json{{"position", vec(p.translation())}, {"orientation", json::array({pq.x(), pq.y(), pq.z(), pq.w()})}};
  };
  for (const auto& m : frame.models) {
    models.push_back({{"id", m.spec.id},
                      {"model", m.spec.model.name},
                      {"label", m.label},
                      {"pose_world", pose(m.spec.model_to_world)},
                      {"pose_camera", pose(m.model_to_camera)},
                      {"visible_points", m.visible_points},
                      {"silhouette_pixels", m.silhouette_pixels},
                      {"visible_fraction", m.visible_fraction}});
  }
  out["models"] = std::move(models);
  return out.dump(2);
}

std::string SemanticMapYaml(const RenderedFrame& frame) {
  const TableSpec& table = frame.spec.table;
  const double reach = 0.4;
  std::ostringstream out;
  out.precision(10);
  out << "# Semantic map of synthetic scene " << frame.spec.seed << " (world frame, metres)\n"
      << "regions:\n"
      << "  - name: table\n"
      << "    center: [" << table.center.x() << ", " << table.center.y() << ", "
      << table.height + (reach - table.thickness) / 2 << "]\n"
      << "    size: [" << table.size.x() << ", " << table.size.y() << ", " << reach + table.thickness << "]\n"
      << "  - name: floor\n"
      << "    center: [" << table.center.x() << ", " << table.center.y() << ", 0.15]\n"
      << "    size: [20, 20, 0.4]\n";
  return out.str();
}

void WriteFrame(const std::string& dir, const std::string& stem, const RenderedFrame& frame) {
  WriteFrame(dir, stem, frame, frame.spec.camera_to_world);
}

void WriteFrame(const std::string& dir, const std::string& stem, const RenderedFrame& frame,
                const std::optional<Eigen::Isometry3d>& reported_pose) {
  namespace fs = std::filesystem;
  const fs::path root(dir);
  std::error_code ec;
  for (const char* sub : {"pcd", "rgbd/rgb", "rgbd/depth", "labels", "truth", "semantic_maps"}) {
    fs::create_directories(root / sub, ec);
    if (ec) throw IoError((root / sub).string() + ": cannot create: " + ec.message());
  }
  WritePcd((root / "pcd" / (stem + ".pcd")).string(), frame.cloud, PcdEncoding::kBinaryCompressed);
  WriteImage((root / "rgbd/rgb" / (stem + ".png")).string(), frame.color);
  WriteImage((root / "rgbd/depth" / (stem + ".png")).string(), frame.depth);
  WriteImage((root / "labels" / (stem + ".png")).string(), frame.labels);
  std::ofstream((root / "truth" / (stem + ".json")).string()) << TruthJson(frame) << "\n";
  std::ofstream((root / "semantic_maps" / (stem + ".yaml")).string()) << SemanticMapYaml(frame);

  const auto& k = frame.spec.intrinsics;
  std::ofstream camera((root / "rgbd/camera.yaml").string());
  camera.precision(10);
  camera << "width: " << k.width << "\nheight: " << k.height << "\nfx: " << k.fx << "\nfy: " << k.fy
         << "\ncx: " << k.cx << "\ncy: " << k.cy << "\ndepth_scale: " << k.depth_scale << "\n";
  if (!reported_pose) return;
  const Eigen::Quaterniond q(reported_pose->linear());
  const Eigen::Vector3d t = reported_pose->translation();
  for (const char* sub : {"pcd", "rgbd"}) {
    std::ofstream poses((root / sub / "poses.txt").string(), std::ios::app);
    poses.precision(10);
    poses << stem << " " << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " " << q.y() << " "
          << q.z() << " " << q.w() << "\n";
    if (!poses) throw IoError((root / sub / "poses.txt").string() + ": cannot write");
  }
}

}  // namespace percas::synth
