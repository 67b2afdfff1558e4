#include "euroc_vision/filters.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace euroc_vision {

bool insidePrimitive(const Primitive& prim, const Eigen::Vector3d& p, double margin) {
  const Eigen::Vector3d q = prim.pose.inverse() * p;
  switch (prim.type) {
    case Shape::BOX:
      return std::abs(q.x()) <= prim.size.x() / 2 + margin &&
             std::abs(q.y()) <= prim.size.y() / 2 + margin &&
             std::abs(q.z()) <= prim.size.z() / 2 + margin;
    case Shape::CYLINDER:
      return std::abs(q.z()) <= prim.length / 2 + margin &&
             q.head<2>().norm() <= prim.radius + margin;
    case Shape::SPHERE:
      return q.norm() <= prim.radius + margin;
  }
  return false;
}

CloudRGB::Ptr removeInside(const CloudRGB& in, const std::vector<Primitive>& prims, double margin,
                           CloudRGB* inside_points) {
  CloudRGB::Ptr out(new CloudRGB);
  out->reserve(in.size());
  // A cheap bounding-sphere test first: most points are far from most links.
  std::vector<double> reach(prims.size());
  for (size_t i = 0; i < prims.size(); ++i) {
    const Primitive& p = prims[i];
    const double r = p.type == Shape::BOX        ? p.size.norm() / 2
                     : p.type == Shape::CYLINDER ? std::hypot(p.radius, p.length / 2)
                                                 : p.radius;
    reach[i] = r + margin;
  }
  for (const auto& pt : in) {
    const Eigen::Vector3d p(pt.x, pt.y, pt.z);
    bool inside = false;
    for (size_t i = 0; i < prims.size() && !inside; ++i) {
      if ((p - prims[i].pose.translation()).squaredNorm() > reach[i] * reach[i]) continue;
      inside = insidePrimitive(prims[i], p, margin);
    }
    if (!inside)
      out->push_back(pt);
    else if (inside_points != nullptr)
      inside_points->push_back(pt);
  }
  out->width = static_cast<uint32_t>(out->size());
  out->height = 1;
  return out;
}

CloudRGB::Ptr cropBox(const CloudRGB& in, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  CloudRGB::Ptr out(new CloudRGB);
  for (const auto& p : in)
    if (p.x >= lo.x() && p.y >= lo.y() && p.z >= lo.z() && p.x <= hi.x() && p.y <= hi.y() &&
        p.z <= hi.z())
      out->push_back(p);
  out->width = static_cast<uint32_t>(out->size());
  out->height = 1;
  return out;
}

CloudRGB::Ptr voxelize(const CloudRGB& in, double leaf) {
  CloudRGB::Ptr out(new CloudRGB);
  if (in.empty() || leaf <= 0.0) {
    *out = in;
    return out;
  }
  pcl::VoxelGrid<PointRGB> grid;
  CloudRGB::Ptr src(new CloudRGB(in));
  grid.setInputCloud(src);
  grid.setLeafSize(static_cast<float>(leaf), static_cast<float>(leaf), static_cast<float>(leaf));
  grid.filter(*out);
  return out;
}

TablePlane fitTablePlane(const CloudRGB& in, double sx, double sy, double band, double threshold,
                         size_t min_inliers, double max_tilt) {
  TablePlane plane;
  CloudRGB::Ptr near(new CloudRGB);
  for (const auto& p : in)
    if (std::abs(p.z) < band && std::abs(p.x) <= sx / 2 && std::abs(p.y) <= sy / 2)
      near->push_back(p);
  if (near->size() < min_inliers) return plane;
  pcl::SACSegmentation<PointRGB> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  seg.setAxis(Eigen::Vector3f::UnitZ());
  seg.setEpsAngle(max_tilt);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(threshold);
  seg.setMaxIterations(200);
  seg.setInputCloud(near);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coeffs;
  seg.segment(inliers, coeffs);
  if (inliers.indices.size() < min_inliers || coeffs.values.size() != 4) return plane;
  Eigen::Vector4d c(coeffs.values[0], coeffs.values[1], coeffs.values[2], coeffs.values[3]);
  const double n = c.head<3>().norm();
  if (n <= 0.0) return plane;
  c /= n;
  if (c.z() < 0) c = -c;
  if (std::acos(std::min(1.0, c.z())) > max_tilt) return plane;
  plane.coefficients = c;
  plane.fitted = true;
  plane.inliers = inliers.indices.size();
  return plane;
}

void splitTable(const CloudRGB& in, const TablePlane& plane, double height, double sx, double sy,
                CloudRGB* above, CloudRGB* table) {
  above->clear();
  table->clear();
  const Eigen::Vector4d& c = plane.coefficients;
  for (const auto& p : in) {
    const double d = c.x() * p.x + c.y() * p.y + c.z() * p.z + c.w();
    const bool over_table = std::abs(p.x) <= sx / 2 && std::abs(p.y) <= sy / 2;
    if (d > height || !over_table)
      above->push_back(p);
    else
      table->push_back(p);
  }
  above->width = static_cast<uint32_t>(above->size());
  above->height = 1;
  table->width = static_cast<uint32_t>(table->size());
  table->height = 1;
}

Hsv rgbToHsv(uint8_t r8, uint8_t g8, uint8_t b8) {
  const double r = r8 / 255.0, g = g8 / 255.0, b = b8 / 255.0;
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  const double d = mx - mn;
  Hsv out{0.0, mx > 0.0 ? d / mx : 0.0, mx};
  if (d > 0.0) {
    if (mx == r)
      out.h = 60.0 * std::fmod((g - b) / d, 6.0);
    else if (mx == g)
      out.h = 60.0 * ((b - r) / d + 2.0);
    else
      out.h = 60.0 * ((r - g) / d + 4.0);
    if (out.h < 0.0) out.h += 360.0;
  }
  return out;
}

namespace {
double hueDistance(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}
}  // namespace

std::map<std::string, ColorClass> colorClasses(const SceneDescription& desc, double max_tolerance,
                                               double min_saturation, double min_value) {
  // The six named colours: red, yellow, green, cyan, blue, magenta.
  const double named[6] = {0.0, 60.0, 120.0, 180.0, 240.0, 300.0};
  std::map<std::string, ColorClass> classes;
  for (const auto& kv : desc.objects) {
    const auto& rgb = kv.second.rgb;
    const Hsv hsv = rgbToHsv(rgb[0], rgb[1], rgb[2]);
    if (hsv.s < 0.2 || hsv.v < 0.1) continue;
    ColorClass c;
    c.hex = kv.second.color_hex;
    c.hue = hsv.h;
    c.min_saturation = min_saturation;
    c.min_value = min_value;
    classes[c.hex] = c;
  }
  for (auto& kv : classes) {
    double gap = 360.0;
    for (const auto& other : classes)
      if (other.first != kv.first)
        gap = std::min(gap, hueDistance(kv.second.hue, other.second.hue));
    for (double h : named) {
      const double d = hueDistance(kv.second.hue, h);
      if (d > 1.0) gap = std::min(gap, d);
    }
    kv.second.hue_tolerance = std::min(max_tolerance, 0.45 * gap);
  }
  return classes;
}

bool inColorClass(const ColorClass& c, uint8_t r, uint8_t g, uint8_t b) {
  const Hsv hsv = rgbToHsv(r, g, b);
  return hsv.s >= c.min_saturation && hsv.v >= c.min_value &&
         hueDistance(hsv.h, c.hue) <= c.hue_tolerance;
}

std::map<std::string, CloudRGB::Ptr> splitByColor(
    const CloudRGB& in, const std::map<std::string, ColorClass>& classes) {
  std::map<std::string, CloudRGB::Ptr> out;
  for (const auto& kv : classes) out[kv.first].reset(new CloudRGB);
  for (const auto& p : in) {
    for (const auto& kv : classes) {
      if (inColorClass(kv.second, p.r, p.g, p.b)) {
        out[kv.first]->push_back(p);
        break;
      }
    }
  }
  for (auto& kv : out) {
    kv.second->width = static_cast<uint32_t>(kv.second->size());
    kv.second->height = 1;
  }
  return out;
}

}  // namespace euroc_vision
