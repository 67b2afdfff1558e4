// Depth (+ RGB) images to a coloured cloud in the world frame.
#pragma once

#include <cstdint>
#include <vector>

#include "euroc_vision/types.h"

namespace euroc_vision {

struct Intrinsics {
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  bool valid() const { return width > 0 && height > 0 && fx > 0.0 && fy > 0.0; }
};

// Row-major depth along the optical z axis, metres; NaN (or <= 0) = no return.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> data;
};

// Row-major rgb8.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> data;
};

// Per-pixel mean of several frames of one camera; a pixel is kept if it has a return in at
// least `min_valid` of them. Frames of another size than the first are ignored.
DepthImage averageDepth(const std::vector<DepthImage>& frames, int min_valid);

// Free-space ray ends (world) of the pixels without a return within [0, max_range] (NaN, or
// beyond max_range): the sensor saw nothing there up to max_range, so the ray is free up to
// it (as OctoMap's max-range truncation). Every `stride`-th pixel in u and v.
//
// With `box` (the map's bounds), a ray ends where it leaves the box (a quarter of a
// `cell` inside it) if that comes first, and a ray that never crosses the box gives no end.
// The map casts one ray per end cell, so rays cut at the box give one ray per cell of the
// box's faces in view: as many as the far cells need. Ends at max_range instead diverge
// beyond the cells (strided or not): a band of cells between two rays far from the camera
// stays unknown (a depth camera on a cell boundary looking along a grid axis leaves a
// one-cell sheet of them along its centre column).
std::vector<Eigen::Vector3d> missingRayEnds(const DepthImage& depth, const Intrinsics& k_depth,
                                            const Eigen::Isometry3d& T_world_depth,
                                            double max_range, int stride,
                                            const Eigen::AlignedBox3d* box = nullptr,
                                            double cell = 0.0);

// Where the segment from `a` to `b` leaves `box`, as a fraction of it: false if the segment
// does not cross the box. *t_in and *t_out (0..1) bound the part inside.
bool clipSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::AlignedBox3d& box,
                 double* t_in, double* t_out);

// Deprojects every pixel with a return within [min_range, max_range] into the world
// (T_world_depth: the depth camera's optical frame in the world). With `rgb`, each point is
// projected into the RGB camera (T_rgb_depth: depth optical frame in the RGB optical frame)
// and takes the colour of its pixel if it is the nearest point seen there (within
// `occlusion_tolerance`, a z-buffer test, so that the 4 cm baseline does not paint hidden
// points); points without a colour are black (0, 0, 0). Returns an unorganised cloud.
CloudRGB::Ptr depthToCloud(const DepthImage& depth, const Intrinsics& k_depth,
                           const Eigen::Isometry3d& T_world_depth, const RgbImage* rgb,
                           const Intrinsics* k_rgb, const Eigen::Isometry3d& T_rgb_depth,
                           double min_range, double max_range, double occlusion_tolerance);

}  // namespace euroc_vision

namespace euroc_vision {

// The points of an earlier object cloud (world) that a new depth view contradicts: the
// view sees past them (every pixel within `margin` (m, lateral at the point's depth, at
// least one pixel) of the point's pixel has a return more than `tolerance` beyond the
// point, or no return within max_range) where
// the point lies in the view's frustum between min_range and max_range. What is left
// (the points the view confirms, does not see, or sees behind something nearer) is
// returned; `dropped` (if given) counts the rest. The object that was there has moved.
CloudRGB::Ptr removeSeenThrough(const CloudRGB& cloud, const DepthImage& depth,
                                const Intrinsics& k_depth, const Eigen::Isometry3d& T_world_depth,
                                double min_range, double max_range, double tolerance, double margin,
                                size_t* dropped = nullptr);

}  // namespace euroc_vision
