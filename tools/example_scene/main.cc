// Writes a tiny organized RGB-D tabletop sequence (PCD, and rgb/depth PNG
// with camera.yaml) for the README demo and the end-to-end tests: a table
// top with a red box and a blue box in front of a grey wall, seen by a
// 160×120 pinhole camera. Deterministic; not a substitute for the scene
// generator with ground truth.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>

#include "percas/cas/point_cloud.h"
#include "percas/error.h"
#include "percas/io/image_io.h"
#include "percas/io/pcd_io.h"

namespace {

struct Box {
  Eigen::Vector3f min, max;
  percas::Rgb color;
};

// Distance along the ray to an axis-aligned box, if hit.
std::optional<float> HitBox(const Eigen::Vector3f& dir, const Box& box) {
  float t_near = 0, t_far = std::numeric_limits<float>::max();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dir[a]) < 1e-9f) {
      if (0 < box.min[a] || 0 > box.max[a]) return std::nullopt;
      continue;
    }
    float t0 = box.min[a] / dir[a], t1 = box.max[a] / dir[a];
    if (t0 > t1) std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1);
    if (t_near > t_far) return std::nullopt;
  }
  return t_near;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Write a small synthetic tabletop sequence (PCD + rgbd)"};
  std::string out_dir = "example-scene";
  int frames = 3;
  app.add_option("-o,--out", out_dir, "output directory (pcd/ and rgbd/ are created in it)");
  app.add_option("-n,--frames", frames, "number of frames")->check(CLI::Range(1, 1000));
  CLI11_PARSE(app, argc, argv);

  const int width = 160, height = 120;
  const float fx = 130.f, fy = 130.f, cx = 79.5f, cy = 59.5f;
  namespace fs = std::filesystem;
  try {
    fs::create_directories(fs::path(out_dir) / "pcd");
    fs::create_directories(fs::path(out_dir) / "rgbd" / "rgb");
    fs::create_directories(fs::path(out_dir) / "rgbd" / "depth");
    std::ofstream camera(fs::path(out_dir) / "rgbd" / "camera.yaml");
    camera << "width: " << width << "\nheight: " << height << "\nfx: " << fx << "\nfy: " << fy
           << "\ncx: " << cx << "\ncy: " << cy << "\ndepth_scale: 0.001\n";

    for (int f = 0; f < frames; ++f) {
      // The camera looks forward (z) and slightly down at a table 0.4 m below it.
      const float shift = 0.02f * static_cast<float>(f);
      const Box table{{-0.6f, 0.40f, 0.8f}, {0.6f, 0.43f, 1.8f}, {150, 110, 70}};
      const Box red{{-0.25f + shift, 0.25f, 1.1f}, {-0.10f + shift, 0.40f, 1.25f}, {200, 30, 30}};
      const Box blue{{0.10f, 0.30f, 1.2f}, {0.22f, 0.40f, 1.32f}, {30, 60, 200}};
      const Box wall{{-5.f, -5.f, 2.5f}, {5.f, 5.f, 2.6f}, {128, 128, 128}};

      percas::PointCloud cloud(width, height);
      auto& colors = cloud.EnableColors();
      percas::Image rgb(width, height, percas::PixelFormat::kRgb8);
      percas::Image depth(width, height, percas::PixelFormat::kMono16);
      for (int v = 0; v < height; ++v) {
        for (int u = 0; u < width; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * width + u;
          const Eigen::Vector3f dir((u - cx) / fx, (v - cy) / fy, 1.f);
          std::optional<float> best;
          const Box* hit = nullptr;
          for (const Box* b : {&table, &red, &blue, &wall}) {
            auto t = HitBox(dir, *b);
            if (t && (!best || *t < *best)) {
              best = t;
              hit = b;
            }
          }
          // A band of missing depth, as real sensors have at object edges.
          const bool missing = (u + 3 * v + f) % 97 == 0;
          if (hit && !missing) {
            const std::uint16_t mm = static_cast<std::uint16_t>(std::lround(*best * 1000.f));
            const float z = mm / 1000.f;
            cloud.positions()[i] = Eigen::Vector3f(dir.x() * z, dir.y() * z, z);
            depth.row<std::uint16_t>(v)[u] = mm;
          }
          const percas::Rgb c = hit ? hit->color : percas::Rgb{0, 0, 0};
          colors[i] = c;
          for (int ch = 0; ch < 3; ++ch) rgb.row<std::uint8_t>(v)[3 * u + ch] = c[ch];
        }
      }
      const std::string stem = "frame_" + std::to_string(f);
      percas::WritePcd((fs::path(out_dir) / "pcd" / (stem + ".pcd")).string(), cloud,
                       percas::PcdEncoding::kBinaryCompressed);
      percas::WriteImage((fs::path(out_dir) / "rgbd" / "rgb" / (stem + ".png")).string(), rgb);
      percas::WriteImage((fs::path(out_dir) / "rgbd" / "depth" / (stem + ".png")).string(), depth);
    }
  } catch (const std::exception& e) {
    std::cerr << "percas-example-scene: " << e.what() << "\n";
    return 1;
  }
  std::cout << "wrote " << frames << " frames to " << out_dir << "/pcd and " << out_dir << "/rgbd\n";
  return 0;
}
