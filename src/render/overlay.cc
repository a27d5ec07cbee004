#include "percas/render/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>

#include "fnv1a.h"
#include "percas/cas/cas.h"
#include "percas/cas/depth_cloud.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/footprint.h"
#include "percas/typesystem/model_recognition.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/plane.h"
#include "percas/typesystem/shape_label.h"
#include "percas/typesystem/size_label.h"

namespace percas {
namespace {

// An unorganized cloud without a picture is seen through a camera of this size.
constexpr int kVirtualWidth = 640;
constexpr int kVirtualHeight = 480;

Rgb HsvToRgb(double hue, double saturation, double value) {
  const double h = std::fmod(hue, 1.0) * 6.0;
  const int sector = static_cast<int>(h) % 6;
  const double f = h - std::floor(h);
  const double p = value * (1 - saturation), q = value * (1 - saturation * f), t = value * (1 - saturation * (1 - f));
  double r = 0, g = 0, b = 0;
  switch (sector) {
    case 0: r = value, g = t, b = p; break;
    case 1: r = q, g = value, b = p; break;
    case 2: r = p, g = value, b = t; break;
    case 3: r = p, g = q, b = value; break;
    case 4: r = t, g = p, b = value; break;
    default: r = value, g = p, b = q; break;
  }
  auto byte = [](double x) { return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255)); };
  return {byte(r), byte(g), byte(b)};
}

cv::Scalar Cv(const Rgb& c) { return cv::Scalar(c[0], c[1], c[2]); }

// No measurement there: a dark blue-grey, apart from any object's colour.
constexpr Rgb kNoPoint{24, 24, 32};

bool InFront(const Eigen::Vector3f& p) { return PointCloud::IsValid(p) && p.z() > 1e-3f; }

// Where the pinhole `k` sees the point (in front of it).
std::array<double, 2> Project(const OverlayProjection& k, const Eigen::Vector3f& p) {
  return {k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy};
}

// Intrinsics of an image of k's size, for a picture of width × height.
OverlayProjection ScaledTo(const CameraIntrinsics& k, int width, int height) {
  const double sx = static_cast<double>(width) / k.width, sy = static_cast<double>(height) / k.height;
  return {k.fx * sx, k.fy * sy, k.cx * sx, k.cy * sy};
}

bool Usable(const std::optional<CameraIntrinsics>& k) { return k && k->width > 0 && k->height > 0; }

// Near is light, far is dark.
Rgb DepthGrey(float z) {
  const float t = std::clamp((z - 0.3f) / 3.0f, 0.0f, 1.0f);
  const auto g = static_cast<std::uint8_t>(230 - 190 * t);
  return {g, g, g};
}

Image CloudPicture(const PointCloud& cloud) {
  Image out(cloud.width(), cloud.height(), PixelFormat::kRgb8);
  auto* px = reinterpret_cast<Rgb*>(out.data());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.positions()[i];
    if (!PointCloud::IsValid(p)) {
      px[i] = kNoPoint;
    } else {
      px[i] = cloud.has_colors() ? cloud.colors()[i] : DepthGrey(p.z());
    }
  }
  return out;
}

// A camera at the sensor that frames the points in front of it, and the
// cloud drawn through it, nearest point first.
void RenderUnorganized(const PointCloud& cloud, OverlayScene* scene) {
  std::vector<float> a, b;
  for (const auto& p : cloud.positions()) {
    if (InFront(p)) {
      a.push_back(p.x() / p.z());
      b.push_back(p.y() / p.z());
    }
  }
  scene->background = Image(kVirtualWidth, kVirtualHeight, PixelFormat::kRgb8);
  std::fill_n(reinterpret_cast<Rgb*>(scene->background.data()), kVirtualWidth * kVirtualHeight, kNoPoint);
  scene->pixel_of_point.assign(cloud.size(), -1);
  if (a.size() < 2) return;
  auto percentile = [](std::vector<float> v, double q) {
    const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return static_cast<double>(v[k]);
  };
  const double a0 = percentile(a, 0.01), a1 = percentile(a, 0.99);
  const double b0 = percentile(b, 0.01), b1 = percentile(b, 0.99);
  const double f = std::min(0.9 * kVirtualWidth / std::max(a1 - a0, 1e-6), 0.9 * kVirtualHeight / std::max(b1 - b0, 1e-6));
  OverlayProjection k{f, f, kVirtualWidth / 2.0 - f * (a0 + a1) / 2, kVirtualHeight / 2.0 - f * (b0 + b1) / 2};
  scene->projection = k;
  std::vector<float> depth(static_cast<std::size_t>(kVirtualWidth) * kVirtualHeight, INFINITY);
  auto* px = reinterpret_cast<Rgb*>(scene->background.data());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.positions()[i];
    if (!InFront(p)) continue;
    const auto [u, v] = Project(k, p);
    if (!(u >= 0 && u < kVirtualWidth && v >= 0 && v < kVirtualHeight)) continue;
    const int pixel = static_cast<int>(v) * kVirtualWidth + static_cast<int>(u);
    scene->pixel_of_point[i] = pixel;
    if (p.z() < depth[static_cast<std::size_t>(pixel)]) {
      depth[static_cast<std::size_t>(pixel)] = p.z();
      px[pixel] = cloud.has_colors() ? cloud.colors()[i] : DepthGrey(p.z());
    }
  }
}

std::string IdentityTail(const std::string& object_id) {
  // "obj-00000000002a" → "002a": enough to tell objects apart on one picture.
  return object_id.size() > 4 ? object_id.substr(object_id.size() - 4) : object_id;
}

OverlayObject ObjectOf(const Hypothesis& h, const std::vector<int>& pixel_of_point, int width, int height) {
  OverlayObject o;
  const auto* identity = h.Find<ObjectIdentity>();
  o.key = identity ? identity->object_id : h.id();
  int x0 = width, y0 = height, x1 = -1, y1 = -1;
  o.pixels.reserve(h.indices().size());
  for (int i : h.indices()) {
    if (i < 0 || static_cast<std::size_t>(i) >= pixel_of_point.size()) continue;
    const int pixel = pixel_of_point[static_cast<std::size_t>(i)];
    if (pixel < 0) continue;
    o.pixels.push_back(pixel);
    const int x = pixel % width, y = pixel / width;
    x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
  }
  if (x1 >= 0) {
    o.box = Roi{x0, y0, x1 - x0 + 1, y1 - y0 + 1};
  } else if (!h.roi().empty()) {
    // Points unknown (a finished run drawn without its masks): the ROI, clipped.
    const Roi& r = h.roi();
    const int bx0 = std::clamp(r.x, 0, width), by0 = std::clamp(r.y, 0, height);
    const int bx1 = std::clamp(r.x + r.width, 0, width), by1 = std::clamp(r.y + r.height, 0, height);
    if (bx1 > bx0 && by1 > by0) o.box = Roi{bx0, by0, bx1 - bx0, by1 - by0};
  }

  std::string line = identity ? IdentityTail(identity->object_id) : h.id();
  if (const auto* colors = h.Find<ColorLabels>(); colors && !colors->colors.empty()) {
    line += " " + std::string(EnumName(colors->colors.front()));
  }
  const auto* shape = h.Find<ShapeLabel>();
  if (shape) line += " " + std::string(EnumName(shape->shape));
  if (const auto* size = h.Find<SizeLabel>()) line += " " + std::string(EnumName(size->size));
  o.label_lines.push_back(std::move(line));
  if (const auto* r = h.Find<ModelRecognition>(); r && !r->model.empty()) {
    char score[32];
    std::snprintf(score, sizeof score, " %.2f", r->score);
    o.label_lines.push_back(r->model + score);
  }
  const auto* footprint = h.Find<Footprint>();
  o.flat = (shape && shape->shape == ShapeName::kFlat) || (footprint && footprint->shape == FootprintShape::kFlat);
  return o;
}

void DashedRectangle(cv::Mat& image, const cv::Rect& r, const cv::Scalar& color, int thickness) {
  const int dash = 6, gap = 4;
  auto line = [&](cv::Point a, cv::Point b) {
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    for (double s = 0; s < length; s += dash + gap) {
      const double e = std::min(length, s + dash);
      const cv::Point p(a.x + static_cast<int>((b.x - a.x) * s / length), a.y + static_cast<int>((b.y - a.y) * s / length));
      const cv::Point q(a.x + static_cast<int>((b.x - a.x) * e / length), a.y + static_cast<int>((b.y - a.y) * e / length));
      cv::line(image, p, q, color, thickness, cv::LINE_8);
    }
  };
  const cv::Point tl = r.tl(), br(r.x + r.width - 1, r.y + r.height - 1);
  line(tl, {br.x, tl.y});
  line({br.x, tl.y}, br);
  line(br, {tl.x, br.y});
  line({tl.x, br.y}, tl);
}

}  // namespace

Rgb IndexColor(int k) {
  // Golden-ratio steps around the hue circle keep neighbours apart;
  // every third colour is darker so that long sequences stay distinct.
  const double hue = std::fmod(0.13 + 0.618033988749895 * k, 1.0);
  return HsvToRgb(hue, 0.85, k % 3 == 2 ? 0.7 : 1.0);
}

Rgb OverlayColor(std::string_view key) {
  // This basis is a digit short of FNV's own; kept, so that every object
  // keeps the colour earlier runs and pictures gave it.
  return IndexColor(static_cast<int>(detail::Fnv1a(key, 1469598103934665603ULL) % 1000003ULL));
}

Image MaskPreview(const Image& mask) {
  Image out(mask.width(), mask.height(), PixelFormat::kRgb8);
  if (mask.format() != PixelFormat::kMono16) return out;
  for (int y = 0; y < mask.height(); ++y) {
    const auto* in = mask.row<std::uint16_t>(y);
    auto* px = out.row<Rgb>(y);
    for (int x = 0; x < mask.width(); ++x) px[x] = in[x] == 0 ? Rgb{0, 0, 0} : IndexColor(in[x]);
  }
  return out;
}

OverlayScene OverlayBackgroundOf(const Cas& cas) {
  OverlayScene scene;
  const auto& cloud = cas.cloud();
  const auto& color = cas.color();
  const bool have_color = color && color->format() == PixelFormat::kRgb8 && !color->empty();
  if (cloud && !cloud->empty() && !cloud->organized()) {
    if (have_color && Usable(cas.intrinsics())) {
      scene.background = *color;
      const OverlayProjection k = ScaledTo(*cas.intrinsics(), color->width(), color->height());
      scene.projection = k;
      scene.pixel_of_point.assign(cloud->size(), -1);
      for (std::size_t i = 0; i < cloud->size(); ++i) {
        const auto& p = cloud->positions()[i];
        if (!InFront(p)) continue;
        const auto [u, v] = Project(k, p);
        if (u >= 0 && u < color->width() && v >= 0 && v < color->height()) {
          scene.pixel_of_point[i] = static_cast<int>(v) * color->width() + static_cast<int>(u);
        }
      }
    } else {
      RenderUnorganized(*cloud, &scene);
    }
    return scene;
  }
  if (cloud && !cloud->empty()) {
    // Hypotheses index the cloud's grid: the picture takes that grid.
    if (have_color && color->width() == cloud->width() && color->height() == cloud->height()) {
      scene.background = *color;
    } else if (have_color) {
      scene.background = Image(cloud->width(), cloud->height(), PixelFormat::kRgb8);
      const cv::Mat in(color->height(), color->width(), CV_8UC3, const_cast<std::uint8_t*>(color->data()));
      cv::Mat out(cloud->height(), cloud->width(), CV_8UC3, scene.background.data());
      cv::resize(in, out, out.size(), 0, 0, cv::INTER_AREA);
    } else {
      scene.background = CloudPicture(*cloud);
    }
    scene.pixel_of_point.resize(cloud->size());
    for (std::size_t i = 0; i < cloud->size(); ++i) scene.pixel_of_point[i] = static_cast<int>(i);
    // Without intrinsics, the pinhole the grid was taken through.
    const std::optional<CameraIntrinsics> k = Usable(cas.intrinsics()) ? cas.intrinsics() : EstimateIntrinsics(*cloud);
    if (Usable(k)) scene.projection = ScaledTo(*k, cloud->width(), cloud->height());
    return scene;
  }
  if (have_color) {
    scene.background = *color;
  } else {
    scene.background = Image(kVirtualWidth, kVirtualHeight, PixelFormat::kRgb8);
  }
  return scene;
}

OverlayScene OverlaySceneOf(const Cas& cas) {
  OverlayScene scene = OverlayBackgroundOf(cas);
  const int w = scene.background.width(), h = scene.background.height();
  for (const auto& hypothesis : cas.hypotheses()) scene.objects.push_back(ObjectOf(hypothesis, scene.pixel_of_point, w, h));
  if (scene.projection) {
    const auto k = *scene.projection;
    for (const Plane* plane : cas.Select<Plane>()) {
      if (plane->role != PlaneRole::kSupport || plane->hull.size() < 3) continue;
      std::vector<std::array<float, 2>> outline;
      for (const auto& p : plane->hull) {
        if (!InFront(p)) continue;
        const auto [u, v] = Project(k, p);
        outline.push_back({static_cast<float>(u), static_cast<float>(v)});
      }
      if (outline.size() >= 3) scene.support_outlines.push_back(std::move(outline));
    }
  }
  return scene;
}

Image DrawOverlay(const OverlayScene& scene, const OverlayOptions& options) {
  Image out = scene.background;
  if (out.empty() || out.format() != PixelFormat::kRgb8) return out;
  const int w = out.width(), h = out.height();
  auto* px = reinterpret_cast<Rgb*>(out.data());
  const float a = std::clamp(options.tint, 0.0f, 1.0f);
  const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  std::vector<Rgb> colors;
  colors.reserve(scene.objects.size());
  for (const auto& o : scene.objects) colors.push_back(OverlayColor(o.key));
  for (std::size_t j = 0; j < scene.objects.size(); ++j) {
    const Rgb c = colors[j];
    for (int pixel : scene.objects[j].pixels) {
      if (pixel < 0 || static_cast<std::size_t>(pixel) >= n) continue;
      Rgb& p = px[pixel];
      for (int ch = 0; ch < 3; ++ch) p[ch] = static_cast<std::uint8_t>(std::lround((1 - a) * p[ch] + a * c[ch]));
    }
  }
  cv::Mat image(h, w, CV_8UC3, out.data());
  // Lines and text grow with the picture: readable at 640×480 and above.
  const double scale = std::max(1.0, w / 640.0);
  const int thickness = std::max(1, static_cast<int>(std::lround(scale)));
  if (options.support_outlines) {
    for (const auto& outline : scene.support_outlines) {
      std::vector<cv::Point> points;
      for (const auto& p : outline) points.emplace_back(static_cast<int>(std::lround(p[0])), static_cast<int>(std::lround(p[1])));
      cv::polylines(image, points, true, cv::Scalar(255, 230, 40), 2 * thickness, cv::LINE_AA);
    }
  }
  std::vector<cv::Rect> placed;  // label blocks drawn so far
  for (std::size_t j = 0; j < scene.objects.size(); ++j) {
    const auto& o = scene.objects[j];
    if (o.box.empty()) continue;
    const cv::Rect box(o.box.x, o.box.y, o.box.width, o.box.height);
    if (options.boxes) {
      if (o.flat) {
        DashedRectangle(image, box, Cv(colors[j]), thickness);
      } else {
        cv::rectangle(image, box, Cv(colors[j]), thickness, cv::LINE_8);
      }
    }
    if (!options.labels || o.label_lines.empty()) continue;
    const double font = 0.4 * scale;
    int baseline = 0, text_w = 0, line_h = 0;
    for (const auto& line : o.label_lines) {
      const cv::Size s = cv::getTextSize(line, cv::FONT_HERSHEY_SIMPLEX, font, thickness, &baseline);
      text_w = std::max(text_w, s.width);
      line_h = std::max(line_h, s.height + baseline + 2);
    }
    const int block_h = line_h * static_cast<int>(o.label_lines.size()) + 2;
    const int block_w = text_w + 6 + 4;
    // Above the box, inside its top, below it; else below the label it
    // would cover: labels of neighbouring objects stay readable.
    const int x = std::clamp(box.x, 0, std::max(0, w - block_w));
    auto fits = [&](int top) {
      const cv::Rect r(x, std::clamp(top, 0, std::max(0, h - block_h)), block_w, block_h);
      for (const auto& other : placed) {
        if ((r & other).area() > 0) return false;
      }
      return true;
    };
    int y = -1;
    for (int top : {box.y - block_h, box.y, box.y + box.height}) {
      if (top >= 0 && top + block_h <= h && fits(top)) {
        y = top;
        break;
      }
    }
    if (y < 0) y = std::max(0, box.y - block_h);
    for (int tries = 0; tries < 8 && !fits(y); ++tries) {
      for (const auto& other : placed) {
        if ((cv::Rect(x, y, block_w, block_h) & other).area() > 0) y = other.y + other.height;
      }
    }
    y = std::clamp(y, 0, std::max(0, h - block_h));
    const cv::Rect block(x, y, std::min(block_w, w - x), std::min(block_h, h - y));
    placed.push_back(block);
    cv::Mat region = image(block);
    region.setTo(cv::Scalar(20, 20, 20));
    cv::rectangle(image, cv::Rect(x, y, 4, block.height), Cv(colors[j]), cv::FILLED);
    for (std::size_t l = 0; l < o.label_lines.size(); ++l) {
      const int baseline_y = y + 1 + line_h * static_cast<int>(l + 1) - baseline - 1;
      cv::putText(image, o.label_lines[l], cv::Point(x + 7, baseline_y), cv::FONT_HERSHEY_SIMPLEX, font,
                  cv::Scalar(245, 245, 245), thickness, cv::LINE_AA);
    }
  }
  return out;
}

}  // namespace percas
