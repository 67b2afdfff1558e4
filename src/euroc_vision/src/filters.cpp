#include "euroc_vision/filters.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/Eigenvalues>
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

double primitiveDistance(const Primitive& prim, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = prim.pose.inverse() * p;
  switch (prim.type) {
    case Shape::BOX: {
      const Eigen::Vector3d d = q.cwiseAbs() - prim.size / 2;
      return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
    }
    case Shape::CYLINDER: {
      const Eigen::Vector2d d(q.head<2>().norm() - prim.radius, std::abs(q.z()) - prim.length / 2);
      return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
    }
    case Shape::SPHERE:
      return q.norm() - prim.radius;
  }
  return 1e9;
}

namespace {

// The points a view correction fits, in the prior's frame: those within robot_band of a
// robot primitive, and the table's (|z| < table_band, table_inset inside its edges).
struct CorrectionPoints {
  std::vector<Eigen::Vector3d> table, robot;
};

// Every (size / n)-th point, n of them (v as it is when it has no more, or n <= 0).
void thinTo(std::vector<Eigen::Vector3d>* v, int n) {
  if (n <= 0 || static_cast<int>(v->size()) <= n) return;
  std::vector<Eigen::Vector3d> t;
  const double step = static_cast<double>(v->size()) / n;
  for (double i = 0; i < v->size(); i += step) t.push_back((*v)[static_cast<size_t>(i)]);
  v->swap(t);
}

// The cloud's table and robot points (a full image is strided to about a fifth), each
// thinned to max_points.
CorrectionPoints correctionPoints(const CloudRGB& cloud, const std::vector<Primitive>& robot,
                                  double table_sx, double table_sy, const Eigen::Isometry3d& prior,
                                  const ViewCorrectionParams& params) {
  CorrectionPoints out;
  const double hx = table_sx / 2 - params.table_inset, hy = table_sy / 2 - params.table_inset;
  const size_t stride = std::max<size_t>(1, cloud.size() / 60000);  // a full image: ~1/5
  for (size_t i = 0; i < cloud.size(); i += stride) {
    const auto& pt = cloud[i];
    const Eigen::Vector3d p = prior * Eigen::Vector3d(pt.x, pt.y, pt.z);
    bool robot_point = false;
    for (const auto& prim : robot)
      if (insidePrimitive(prim, p, params.robot_band)) {
        robot_point = true;
        break;
      }
    if (robot_point)
      out.robot.push_back(p);
    else if (std::abs(p.z()) < params.table_band && std::abs(p.x()) < hx && std::abs(p.y()) < hy)
      out.table.push_back(p);
  }
  thinTo(&out.table, params.max_points);
  thinTo(&out.robot, params.max_points);
  return out;
}

// The signed distance of p to the nearest robot primitive, and its gradient (central
// differences) in *grad; 1e9 (grad untouched) without primitives.
double robotResidual(const std::vector<Primitive>& robot, const Eigen::Vector3d& p,
                     Eigen::Vector3d* grad) {
  double best = 1e9;
  const Primitive* at = nullptr;
  for (const auto& prim : robot) {
    const double d = primitiveDistance(prim, p);
    if (std::abs(d) < std::abs(best)) best = d, at = &prim;
  }
  if (at == nullptr) return 1e9;
  const double h = 1e-4;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[i] = h;
    (*grad)[i] = (primitiveDistance(*at, p + e) - primitiveDistance(*at, p - e)) / (2 * h);
  }
  return best;
}

// The rms of the residuals within `limit` of the robot points (robot_set) or of the table
// points (their z), moved by D; 0 when none is within it.
double correctionRms(const CorrectionPoints& pts, const std::vector<Primitive>& robot,
                     bool robot_set, const Eigen::Isometry3d& D, double limit) {
  double sq = 0.0;
  int n = 0;
  for (const auto& p0 : robot_set ? pts.robot : pts.table) {
    const Eigen::Vector3d p = D * p0;
    Eigen::Vector3d g;
    const double r = robot_set ? robotResidual(robot, p, &g) : p.z();
    if (std::abs(r) > limit) continue;
    sq += r * r;
    ++n;
  }
  return n ? std::sqrt(sq / n) : 0.0;
}

// One Gauss-Newton step of the correction D (on top of the prior) on the residuals within
// `limit`, the table's and the robot's weighing alike; false when it stops: fewer than 50
// residuals, a step that is not finite, or one that moved less than 1e-5 (m, rad).
bool correctionStep(const CorrectionPoints& pts, const std::vector<Primitive>& robot,
                    bool use_robot, double limit, Eigen::Isometry3d* D) {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  auto add = [&](const Eigen::Vector3d& p, double r, const Eigen::Vector3d& n, double w) {
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = p.cross(n);  // d r / d omega (p' = p + omega x p + t)
    J.tail<3>() = n;
    H += w * J * J.transpose();
    b += w * J * r;
  };
  int nt = 0, nr = 0;
  std::vector<std::pair<Eigen::Vector3d, double>> tr, rr;
  std::vector<Eigen::Vector3d> rg;
  for (const auto& p0 : pts.table) {
    const Eigen::Vector3d p = *D * p0;
    if (std::abs(p.z()) > limit) continue;
    tr.emplace_back(p, p.z());
    ++nt;
  }
  if (use_robot)
    for (const auto& p0 : pts.robot) {
      const Eigen::Vector3d p = *D * p0;
      Eigen::Vector3d g;
      const double r = robotResidual(robot, p, &g);
      if (std::abs(r) > limit || g.norm() < 0.5) continue;
      rr.emplace_back(p, r);
      rg.push_back(g.normalized());
      ++nr;
    }
  if (nt + nr < 50) return false;
  // The two kinds weigh alike (the table has many more points).
  const double wt = nt ? 1.0 / nt : 0.0, wr = nr ? 1.0 / nr : 0.0;
  for (const auto& q : tr) add(q.first, q.second, Eigen::Vector3d::UnitZ(), wt);
  for (size_t i = 0; i < rr.size(); ++i) add(rr[i].first, rr[i].second, rg[i], wr);
  // Only the directions the data pin down move (eigenvalues of H within 1e-3 of the
  // largest; rotations in metres at 1 m): the rest stay at the prior -- e.g. the yaw
  // about a vertical arm link, or x, y and yaw with the table alone.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(H);
  const Eigen::Matrix<double, 6, 1> ev = es.eigenvalues();
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  for (int k = 0; k < 6; ++k)
    if (ev(k) > 1e-3 * ev(5) && ev(k) > 1e-12)
      x -= es.eigenvectors().col(k) * (es.eigenvectors().col(k).dot(b) / ev(k));
  if (!x.allFinite()) return false;
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  const double angle = x.head<3>().norm();
  if (angle > 1e-12)
    step.linear() = Eigen::AngleAxisd(angle, x.head<3>() / angle).toRotationMatrix();
  step.translation() = x.tail<3>();
  *D = step * *D;
  return !(x.tail<3>().norm() < 1e-5 && angle < 1e-5);
}

// How far the correction moves the workspace (the table's corners, 0.5 m above its centre):
// a rotation about the far-away mast moves the origin a lot, so the bound is on the points,
// not on C's translation.
double workspaceMotion(const Eigen::Isometry3d& C, double table_sx, double table_sy) {
  double moved = 0.0;
  for (const Eigen::Vector3d& q :
       {Eigen::Vector3d(table_sx / 2, table_sy / 2, 0),
        Eigen::Vector3d(-table_sx / 2, table_sy / 2, 0),
        Eigen::Vector3d(table_sx / 2, -table_sy / 2, 0),
        Eigen::Vector3d(-table_sx / 2, -table_sy / 2, 0), Eigen::Vector3d(0, 0, 0.5)})
    moved = std::max(moved, (C * q - q).norm());
  return moved;
}

}  // namespace

ViewCorrection fitViewCorrection(const CloudRGB& cloud, const std::vector<Primitive>& robot,
                                 double table_sx, double table_sy, const Eigen::Isometry3d& prior,
                                 const ViewCorrectionParams& params) {
  ViewCorrection out;
  out.correction = prior;
  const CorrectionPoints pts = correctionPoints(cloud, robot, table_sx, table_sy, prior, params);
  out.table_points = static_cast<int>(pts.table.size());
  out.robot_points = static_cast<int>(pts.robot.size());
  const bool use_robot = out.robot_points >= params.min_robot_points;
  if (!use_robot && out.table_points < params.min_robot_points) {
    out.why = "too few table and robot points";
    return out;
  }
  // D: the correction on top of the prior, as applied to the prior-frame points.
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  out.robot_rms_before = use_robot ? correctionRms(pts, robot, true, D, params.trim) : 0.0;
  out.table_rms_before = correctionRms(pts, robot, false, D, params.trim);
  // Trimming: loose at first (the prior may be centimetres off), then params.trim.
  for (int it = 0; it < params.iterations; ++it)
    if (!correctionStep(pts, robot, use_robot, it < 3 ? 3 * params.trim : params.trim, &D)) break;
  out.robot_rms_after = use_robot ? correctionRms(pts, robot, true, D, params.trim) : 0.0;
  out.table_rms_after = correctionRms(pts, robot, false, D, params.trim);
  const Eigen::Isometry3d C = D * prior;
  const double rot = Eigen::AngleAxisd(C.linear()).angle();
  if (workspaceMotion(C, table_sx, table_sy) > params.max_translation ||
      rot > params.max_rotation || !C.matrix().allFinite()) {
    out.why = "correction out of bounds";
    return out;
  }
  // The robot must fit clearly better than before (else the table alone moved it, or the
  // robot points are not the robot).
  if (use_robot && !(out.robot_rms_after < params.min_improvement * out.robot_rms_before &&
                     out.robot_rms_after < params.max_robot_rms)) {
    out.why = "the robot does not fit better";
    return out;
  }
  out.correction = C;
  out.ok = true;
  if (!use_robot) out.why = "no robot in view: table only";
  return out;
}

bool estimateMountOffset(const std::vector<std::vector<MountSighting>>& groups, double min_turn,
                         double max_offset, Eigen::Vector3d* offset, int* observable) {
  // object_i - mean object = (R_i - mean R) * offset, within each group.
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  for (const auto& g : groups) {
    if (g.size() < 2) continue;
    Eigen::Matrix3d mean_R = Eigen::Matrix3d::Zero();
    Eigen::Vector3d mean_o = Eigen::Vector3d::Zero();
    for (const auto& s : g) {
      mean_R += s.T_world_tcp.linear();
      mean_o += s.object;
    }
    mean_R /= static_cast<double>(g.size());
    mean_o /= static_cast<double>(g.size());
    for (const auto& s : g) {
      const Eigen::Matrix3d A = s.T_world_tcp.linear() - mean_R;
      N += A.transpose() * A;
      r += A.transpose() * (s.object - mean_o);
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(N);
  if (eig.info() != Eigen::Success) return false;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  int used = 0;
  for (int i = 0; i < 3; ++i) {
    const double lambda = eig.eigenvalues()(i);
    if (!(lambda > 0.0) || std::sqrt(2.0 * lambda) < min_turn) continue;
    const Eigen::Vector3d v = eig.eigenvectors().col(i);
    x += v * (v.dot(r) / lambda);
    ++used;
  }
  if (observable) *observable = used;
  if (used == 0 || !x.allFinite() || x.norm() > max_offset) return false;
  *offset = x;
  return true;
}

double boundingRadius(const Primitive& p) {
  return p.type == Shape::BOX        ? p.size.norm() / 2
         : p.type == Shape::CYLINDER ? std::hypot(p.radius, p.length / 2)
                                     : p.radius;
}

CloudRGB::Ptr removeInside(const CloudRGB& in, const std::vector<Primitive>& prims, double margin,
                           CloudRGB* inside_points) {
  CloudRGB::Ptr out(new CloudRGB);
  out->reserve(in.size());
  // A cheap bounding-sphere test first: most points are far from most links.
  std::vector<double> reach(prims.size());
  for (size_t i = 0; i < prims.size(); ++i) {
    reach[i] = boundingRadius(prims[i]) + margin;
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

CloudRGB::Ptr removeColourNear(const CloudRGB& in, const ColorClass& cls,
                               const Eigen::Vector3d& centre, double radius) {
  CloudRGB::Ptr out(new CloudRGB);
  out->reserve(in.size());
  const double r2 = radius * radius;
  for (const auto& pt : in) {
    const Eigen::Vector3d p(pt.x, pt.y, pt.z);
    if ((p - centre).squaredNorm() <= r2 && inColorClass(cls, pt.r, pt.g, pt.b)) continue;
    out->push_back(pt);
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

double planeNoise(const CloudRGB& table, const TablePlane& plane, double leaf, size_t min_points) {
  const CloudRGB::Ptr cells = voxelize(table, leaf);
  if (cells->size() < std::max<size_t>(min_points, 1)) return 0.0;
  const Eigen::Vector4d& c = plane.coefficients;
  std::vector<double> d;
  d.reserve(cells->size());
  for (const auto& p : *cells) d.push_back(c.x() * p.x + c.y() * p.y + c.z() * p.z + c.w());
  const auto median = [](std::vector<double> v) {
    const size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + mid, v.end());
    return v[mid];
  };
  const double m = median(d);
  for (double& v : d) v = std::abs(v - m);
  return 1.4826 * median(d);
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
