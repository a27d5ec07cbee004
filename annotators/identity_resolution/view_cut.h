#pragma once

#include <Eigen/Core>
#include <vector>

#include "percas/cas/point_cloud.h"

namespace percas::annotators::identity {

// Whether the view of an object in an organized cloud shows all of it, or
// only a part whose box is a lower bound of the object's.
struct ViewCut {
  bool truncated = false;  // points on the image's outer two pixels
  bool occluded = false;   // a nearer surface borders it in the image
  // The view's highest points border the image's edge, a nearer surface
  // or a higher view at their depth: its height (the top above the
  // support) may be short.
  bool top_cut = false;
  bool cut() const { return truncated || occluded; }
};

struct ViewCutOptions {
  // Metres, plus depth_ratio of the depth, by which a bordering surface must
  // be nearer to hide part of the view: beyond a structured-light sensor's
  // noise and the steps along one object's own surface.
  double margin = 0.02;
  double depth_ratio = 0.02;
  // Pixels looked past from the view's rim for the next measured one: the
  // shadows and dropped edge points between an object and what hides it.
  int reach = 4;
  // An occluded view has at least this many rim pixels bordering a nearer
  // surface, and this share of its rim.
  int min_occluded_rim = 5;
  double min_occluded_share = 0.02;
  // A cut rim point within top_margin metres plus top_share of the view's
  // visible height of its highest point cuts its top.
  double top_margin = 0.01;
  double top_share = 0.1;
};

// The frame's other views. A segmentation may split one object into
// pieces as occlusion does, without a nearer surface to show it: a view
// whose highest points border another view at their own depth that rises
// higher may be the lower piece of one object, so its top is cut.
struct FrameViews {
  const std::vector<int>* owner = nullptr;  // per pixel of the cloud: its view, -1 none
  const std::vector<float>* tops = nullptr;  // per view: its highest point along up
  int self = -1;                             // this view's index
};

// The pixel owners and tops that FrameViews points into, for one frame.
struct ViewMap {
  std::vector<int> owner;
  std::vector<float> tops;
  FrameViews Of(int self) const { return FrameViews{&owner, &tops, self}; }
};

// `views[k]` are view k's points in `cloud` and `ups[k]` its support's
// normal (zero: unknown, and it rises nowhere). A pixel in two views is the
// later one's; an unorganized cloud has no owners.
ViewMap MapViews(const PointCloud& cloud, const std::vector<const std::vector<int>*>& views,
                 const std::vector<Eigen::Vector3f>& ups);

// `indices` are the view's points in `cloud`; `up` is the support's normal
// in the cloud's frame (zero: unknown, and any cut may cut the top). An
// unorganized cloud gives an uncut view (nothing to tell otherwise).
ViewCut CutOf(const PointCloud& cloud, const std::vector<int>& indices, const Eigen::Vector3f& up = Eigen::Vector3f::Zero(),
              const ViewCutOptions& options = {}, const FrameViews& others = {});

}  // namespace percas::annotators::identity
