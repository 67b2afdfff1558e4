#include "euroc_vision/cloud.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace euroc_vision {

DepthImage averageDepth(const std::vector<DepthImage>& frames, int min_valid) {
  DepthImage out;
  if (frames.empty()) return out;
  out.width = frames[0].width;
  out.height = frames[0].height;
  const size_t n = static_cast<size_t>(out.width) * out.height;
  std::vector<double> sum(n, 0.0);
  std::vector<int> count(n, 0);
  for (const auto& f : frames) {
    if (f.width != out.width || f.height != out.height || f.data.size() != n) continue;
    for (size_t i = 0; i < n; ++i) {
      const float d = f.data[i];
      if (std::isfinite(d) && d > 0.0f) {
        sum[i] += d;
        ++count[i];
      }
    }
  }
  out.data.assign(n, std::numeric_limits<float>::quiet_NaN());
  for (size_t i = 0; i < n; ++i)
    if (count[i] >= std::max(1, min_valid)) out.data[i] = static_cast<float>(sum[i] / count[i]);
  return out;
}

bool clipSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::AlignedBox3d& box,
                 double* t_in, double* t_out) {
  // The slab method: the part of the segment within each pair of faces, intersected.
  double lo = 0.0, hi = 1.0;
  const Eigen::Vector3d d = b - a;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (a[k] < box.min()[k] || a[k] > box.max()[k]) return false;
      continue;
    }
    double t0 = (box.min()[k] - a[k]) / d[k], t1 = (box.max()[k] - a[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  *t_in = lo;
  *t_out = hi;
  return true;
}

std::vector<Eigen::Vector3d> missingRayEnds(const DepthImage& depth, const Intrinsics& kd,
                                            const Eigen::Isometry3d& T_world_depth,
                                            double max_range, int stride,
                                            const Eigen::AlignedBox3d* box, double cell) {
  std::vector<Eigen::Vector3d> ends;
  if (!kd.valid() || depth.width != kd.width || depth.height != kd.height || stride < 1 ||
      depth.data.size() != static_cast<size_t>(depth.width) * depth.height)
    return ends;
  const Eigen::Vector3d origin = T_world_depth.translation();
  for (int v = 0; v < depth.height; v += stride) {
    for (int u = 0; u < depth.width; u += stride) {
      const float z = depth.data[static_cast<size_t>(v) * depth.width + u];
      if (std::isfinite(z) && z <= max_range) continue;
      const Eigen::Vector3d dir((u - kd.cx) / kd.fx, (v - kd.cy) / kd.fy, 1.0);
      const Eigen::Vector3d end = T_world_depth * (dir.normalized() * max_range);
      if (box == nullptr) {
        ends.push_back(end);
        continue;
      }
      double t_in = 0.0, t_out = 1.0;
      if (!clipSegment(origin, end, *box, &t_in, &t_out)) continue;
      if (t_out >= 1.0) {
        ends.push_back(end);
        continue;
      }
      // a quarter of a cell back inside, so that the end lies in the box's last cell
      const double t = std::max(t_in, t_out - 0.25 * cell / max_range);
      ends.push_back(origin + t * (end - origin));
    }
  }
  return ends;
}

CloudRGB::Ptr depthToCloud(const DepthImage& depth, const Intrinsics& kd,
                           const Eigen::Isometry3d& T_world_depth, const RgbImage* rgb,
                           const Intrinsics* kr, const Eigen::Isometry3d& T_rgb_depth,
                           double min_range, double max_range, double occlusion_tolerance) {
  CloudRGB::Ptr cloud(new CloudRGB);
  if (!kd.valid() || depth.width != kd.width || depth.height != kd.height ||
      depth.data.size() != static_cast<size_t>(depth.width) * depth.height)
    return cloud;
  const bool colour = rgb != nullptr && kr != nullptr && kr->valid() && rgb->width == kr->width &&
                      rgb->height == kr->height &&
                      rgb->data.size() == static_cast<size_t>(rgb->width) * rgb->height * 3;
  std::vector<Eigen::Vector3d> pts;  // depth optical frame
  pts.reserve(depth.data.size());
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.data[static_cast<size_t>(v) * depth.width + u];
      if (!std::isfinite(z) || z < min_range || z > max_range) continue;
      pts.emplace_back((u - kd.cx) / kd.fx * z, (v - kd.cy) / kd.fy * z, z);
    }
  }
  // Project into the RGB camera; a z-buffer keeps only the nearest point per RGB pixel.
  std::vector<int> pix(pts.size(), -1);
  std::vector<float> zbuf;
  std::vector<double> zr(pts.size(), 0.0);
  if (colour) {
    zbuf.assign(static_cast<size_t>(kr->width) * kr->height, std::numeric_limits<float>::max());
    for (size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector3d q = T_rgb_depth * pts[i];
      if (q.z() <= 1e-6) continue;
      const long u = std::lround(kr->fx * q.x() / q.z() + kr->cx);
      const long v = std::lround(kr->fy * q.y() / q.z() + kr->cy);
      if (u < 0 || v < 0 || u >= kr->width || v >= kr->height) continue;
      pix[i] = static_cast<int>(v * kr->width + u);
      zr[i] = q.z();
      float& zb = zbuf[pix[i]];
      if (q.z() < zb) zb = static_cast<float>(q.z());
    }
  }
  cloud->reserve(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d w = T_world_depth * pts[i];
    PointRGB p;
    p.x = static_cast<float>(w.x());
    p.y = static_cast<float>(w.y());
    p.z = static_cast<float>(w.z());
    p.r = p.g = p.b = 0;
    if (colour && pix[i] >= 0 && zr[i] <= zbuf[pix[i]] + occlusion_tolerance) {
      const uint8_t* c = &rgb->data[static_cast<size_t>(pix[i]) * 3];
      p.r = c[0];
      p.g = c[1];
      p.b = c[2];
    }
    cloud->push_back(p);
  }
  cloud->width = static_cast<uint32_t>(cloud->size());
  cloud->height = 1;
  cloud->is_dense = true;
  return cloud;
}

}  // namespace euroc_vision

namespace euroc_vision {

CloudRGB::Ptr removeSeenThrough(const CloudRGB& cloud, const DepthImage& depth,
                                const Intrinsics& kd, const Eigen::Isometry3d& T_world_depth,
                                double min_range, double max_range, double tolerance, double margin,
                                size_t* dropped) {
  CloudRGB::Ptr out(new CloudRGB);
  out->reserve(cloud.size());
  const Eigen::Isometry3d T_depth_world = T_world_depth.inverse();
  size_t n_dropped = 0;
  for (const auto& p : cloud) {
    const Eigen::Vector3d q = T_depth_world * Eigen::Vector3d(p.x, p.y, p.z);
    bool stale = false;
    if (q.z() > min_range && q.z() < max_range && kd.valid() && depth.width == kd.width) {
      const long u = std::lround(kd.fx * q.x() / q.z() + kd.cx);
      const long v = std::lround(kd.fy * q.y() / q.z() + kd.cy);
      const long r = std::max(1L, static_cast<long>(std::ceil(margin * kd.fx / q.z())));
      if (u >= r && v >= r && u < depth.width - r && v < depth.height - r) {
        stale = true;  // until a neighbour pixel sees the point or something in front of it
        for (long dv = -r; dv <= r && stale; ++dv)
          for (long du = -r; du <= r && stale; ++du) {
            const float d = depth.data[static_cast<size_t>(v + dv) * depth.width + (u + du)];
            const bool no_return = !std::isfinite(d) || d <= 0.0f || d > max_range;
            if (!no_return && d <= q.z() + tolerance) stale = false;
          }
      }
    }
    if (stale)
      ++n_dropped;
    else
      out->push_back(p);
  }
  out->width = static_cast<uint32_t>(out->size());
  out->height = 1;
  if (dropped) *dropped = n_dropped;
  return out;
}

}  // namespace euroc_vision
