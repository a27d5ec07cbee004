#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "percas/cas/image.h"
#include "percas/cas/point_cloud.h"
#include "percas/cas/roi.h"

namespace percas {

class Cas;

// One hypothesis as an overlay draws it.
struct OverlayObject {
  std::string key;                       // picks the colour: the identity, else the hypothesis id
  Roi box;                               // in the overlay's pixels
  std::vector<int> pixels;               // row-major indices into the background
  std::vector<std::string> label_lines;  // "a3f9 red cylinder small", "model mug 0.82"
  bool flat = false;                     // outlined dashed
};

// Pinhole projection into the background's pixels.
struct OverlayProjection {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

// What DrawOverlay draws: a picture of the frame and where its objects are in it.
struct OverlayScene {
  Image background;  // RGB8
  // Background pixel of each cloud point (row-major index), -1 outside it.
  std::vector<int> pixel_of_point;
  // How sensor-frame points project into the background, when known (given
  // intrinsics, estimated from an organized cloud, or the virtual camera a
  // cloud without an image is rendered through).
  std::optional<OverlayProjection> projection;
  std::vector<OverlayObject> objects;
  std::vector<std::vector<std::array<float, 2>>> support_outlines;  // support planes' hulls, pixels
};

struct OverlayOptions {
  float tint = 0.45f;  // share of the object's colour in each of its pixels
  bool boxes = true;
  bool labels = true;
  bool support_outlines = true;
};

// The frame's picture: its colour view (resampled to an organized cloud's
// grid when their sizes differ), else the cloud's colours or its depth in
// grey; an unorganized cloud is rendered through a virtual camera at the
// sensor that frames its points.
OverlayScene OverlayBackgroundOf(const Cas& cas);
// The background with every hypothesis of the CAS and its support planes.
OverlayScene OverlaySceneOf(const Cas& cas);
// Draws tints, boxes, labels and outlines; the background is not changed.
Image DrawOverlay(const OverlayScene& scene, const OverlayOptions& options = {});

// A colour of its own for each key, the same in every frame and every run.
Rgb OverlayColor(std::string_view key);
// The k-th of a sequence of well-separated colours (k ≥ 1).
Rgb IndexColor(int k);
// A 16-bit object mask (0 nothing, k object k) as a colour picture.
Image MaskPreview(const Image& mask);

}  // namespace percas
