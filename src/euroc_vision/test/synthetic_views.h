// Test code: synthetic depth views of a table scene for the obstacle map (gtest, map_bench).
// A pinhole depth camera ray-casts a few boxes on the 2 m x 2 m table (one of them a post
// that leaves the map's bounds), the table top and a floor beyond the bounds; range noise
// from a seeded RNG. The view is split as the node splits it: box and floor points are hits,
// table points clear their ray up to the (per view slightly offset) table plane, pixels
// that see nothing clear up to the maximum range (every `stride`-th row and column).
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace euroc_vision {
namespace synthetic {

struct Box {
  Eigen::Isometry3d pose;  // centre
  Eigen::Vector3d size;
};

struct View {
  Eigen::Vector3d origin;
  std::vector<Eigen::Vector3d> hits, clear_only;
};

inline Box makeBox(double x, double y, double z, double yaw, double sx, double sy, double sz) {
  Box b;
  b.pose = Eigen::Translation3d(x, y, z) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  b.size = Eigen::Vector3d(sx, sy, sz);
  return b;
}

inline std::vector<Box> sceneBoxes() {
  return {makeBox(0.30, 0.20, 0.03, 0.4, 0.06, 0.06, 0.06),
          makeBox(-0.25, 0.10, 0.10, 0.0, 0.05, 0.05, 0.20),
          makeBox(0.10, -0.35, 0.075, -0.7, 0.30, 0.10, 0.15),
          makeBox(-0.40, -0.30, 0.02, 1.1, 0.12, 0.04, 0.04),
          makeBox(0.55, -0.05, 0.125, 0.2, 0.10, 0.20, 0.25),
          // a post at the table's corner, higher than the bounds
          makeBox(0.95, 0.95, 0.85, 0.0, 0.08, 0.08, 1.7)};
}

// Ray parameter of the nearest intersection with the box, or +inf.
inline double rayBox(const Box& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Isometry3d inv = b.pose.inverse();
  const Eigen::Vector3d lo = inv * o, ld = inv.linear() * d, h = b.size / 2;
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(ld[i]) < 1e-12) {
      if (std::abs(lo[i]) > h[i]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (-h[i] - lo[i]) / ld[i], c = (h[i] - lo[i]) / ld[i];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0 > 0.0 ? t0 : std::numeric_limits<double>::infinity();
}

// The camera at `origin` looking at `target` (image x to the right, y down).
inline View renderView(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, int width,
                       int height, unsigned seed, int stride = 4, double max_range = 3.5) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> plane_offset(-0.001, 0.001);
  const double table_z = plane_offset(rng);  // the plane the node would fit
  const Eigen::Vector3d fwd = (target - origin).normalized();
  Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-6) right = Eigen::Vector3d::UnitX();
  right.normalize();
  const Eigen::Vector3d down = fwd.cross(right);
  const double f = width / (2 * std::tan(62.0 * M_PI / 180.0 / 2));
  const std::vector<Box> boxes = sceneBoxes();
  View v;
  v.origin = origin;
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col) {
      const Eigen::Vector3d d =
          (fwd + right * ((col + 0.5 - width / 2.0) / f) + down * ((row + 0.5 - height / 2.0) / f))
              .normalized();
      double t = std::numeric_limits<double>::infinity();
      int what = 0;  // 1 box, 2 table, 3 floor
      for (const Box& b : boxes) {
        const double tb = rayBox(b, origin, d);
        if (tb < t) t = tb, what = 1;
      }
      if (d.z() < 0.0) {
        const double tt = -origin.z() / d.z();
        const Eigen::Vector3d p = origin + tt * d;
        if (tt < t && std::abs(p.x()) < 1.0 && std::abs(p.y()) < 1.0) t = tt, what = 2;
        const double tf = (-0.75 - origin.z()) / d.z();
        const Eigen::Vector3d q = origin + tf * d;
        if (tf < t && q.head<2>().norm() < 2.2) t = tf, what = 3;
      }
      if (what == 0 || t > max_range) {
        if (row % stride == 0 && col % stride == 0) v.clear_only.push_back(origin + max_range * d);
        continue;
      }
      // Range noise of a structured-light camera: ~1.5 mm at 1 m, growing with the square.
      const double measured = t + unit(rng) * (0.0005 + 0.0012 * t * t);
      const Eigen::Vector3d p = origin + measured * d;
      if (what == 2) {
        // The node clears table rays up to its fitted plane, not to the noisy point.
        const double tp = (table_z - origin.z()) / d.z();
        if (tp > 0.0) v.clear_only.push_back(origin + tp * d);
      } else {
        v.hits.push_back(p);
      }
    }
  return v;
}

// Views from around the table at about 1.2 m (two of them outside the map's bounds) and one
// from close above, each with its own seed.
inline std::vector<View> sceneViews(int width = 640, int height = 480, unsigned seed = 1) {
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> poses = {
      {{0.0, -1.2, 1.0}, {0.0, 0.0, 0.0}},      {{0.9, -0.8, 1.1}, {0.1, 0.0, 0.05}},
      {{-1.0, -0.6, 1.2}, {0.0, 0.1, 0.0}},     {{0.25, 0.2, 0.45}, {0.3, 0.2, 0.0}},
      {{0.8, 0.9, 1.6}, {0.0, 0.0, 0.1}},       {{-0.5, 1.3, 0.8}, {-0.1, -0.1, 0.0}},
      {{-0.05, -1.15, 1.05}, {0.05, 0.0, 0.0}}, {{0.0, -0.3, 1.3}, {0.0, 0.0, 0.0}}};
  std::vector<View> views;
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back(renderView(poses[i].first, poses[i].second, width, height,
                               seed * 1000 + static_cast<unsigned>(i)));
  return views;
}

// Boxes like the robot's links that the node clears after a view (clearBox).
inline std::vector<Box> robotBoxes() {
  return {makeBox(0.0, -0.9, 0.3, 0.0, 0.16, 0.16, 0.6),
          makeBox(0.1, -0.7, 0.65, 0.6, 0.1, 0.4, 0.1),
          makeBox(0.25, -0.45, 0.45, -0.3, 0.08, 0.08, 0.35),
          makeBox(0.3, 0.2, 0.06, 0.4, 0.07, 0.07, 0.07)};  // the held cube, picked
}

}  // namespace synthetic
}  // namespace euroc_vision
