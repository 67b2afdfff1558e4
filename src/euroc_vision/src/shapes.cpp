#include "euroc_vision/shapes.h"

#include <pcl/kdtree/kdtree_flann.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "euroc_vision/filters.h"

namespace euroc_vision {
namespace {

void addPoint(CloudN* cloud, const Eigen::Isometry3d& T, const Eigen::Vector3d& p,
              const Eigen::Vector3d& n) {
  const Eigen::Vector3d q = T * p;
  const Eigen::Vector3d m = T.linear() * n;
  PointN pt;
  pt.x = static_cast<float>(q.x());
  pt.y = static_cast<float>(q.y());
  pt.z = static_cast<float>(q.z());
  pt.normal_x = static_cast<float>(m.x());
  pt.normal_y = static_cast<float>(m.y());
  pt.normal_z = static_cast<float>(m.z());
  pt.curvature = 0.0f;
  cloud->push_back(pt);
}

// Sample positions centred on [-L/2, L/2] (symmetric, so that the sampling itself has the
// symmetries of the shape).
std::vector<double> samples(double length, double spacing) {
  const int n = std::max(1, static_cast<int>(std::ceil(length / spacing)));
  std::vector<double> out(n);
  for (int i = 0; i < n; ++i) out[i] = (i + 0.5) * length / n - length / 2;
  return out;
}

void sampleShape(const Shape& s, double spacing, CloudN* out) {
  const Eigen::Isometry3d& T = s.pose;
  if (s.type == Shape::BOX) {
    for (int axis = 0; axis < 3; ++axis) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (int sign = -1; sign <= 1; sign += 2) {
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        n[axis] = sign;
        for (double u : samples(s.size[a], spacing))
          for (double v : samples(s.size[b], spacing)) {
            Eigen::Vector3d p;
            p[axis] = sign * s.size[axis] / 2;
            p[a] = u;
            p[b] = v;
            addPoint(out, T, p, n);
          }
      }
    }
  } else if (s.type == Shape::CYLINDER) {
    const int ring = std::max(8, static_cast<int>(std::ceil(2 * M_PI * s.radius / spacing)));
    for (double z : samples(s.length, spacing))
      for (int k = 0; k < ring; ++k) {
        const double a = 2 * M_PI * k / ring;
        const Eigen::Vector3d n(std::cos(a), std::sin(a), 0.0);
        addPoint(out, T, Eigen::Vector3d(s.radius * n.x(), s.radius * n.y(), z), n);
      }
    for (int sign = -1; sign <= 1; sign += 2)
      for (double r : samples(s.radius, spacing / 2)) {
        const double rr = r + s.radius / 2;  // radii in (0, radius)
        const int m = std::max(1, static_cast<int>(std::ceil(2 * M_PI * rr / spacing)));
        for (int k = 0; k < m; ++k) {
          const double a = 2 * M_PI * k / m;
          addPoint(out, T, Eigen::Vector3d(rr * std::cos(a), rr * std::sin(a), sign * s.length / 2),
                   Eigen::Vector3d(0, 0, sign));
        }
      }
  } else {
    const int rings = std::max(4, static_cast<int>(std::ceil(M_PI * s.radius / spacing)));
    for (int i = 0; i <= rings; ++i) {
      const double th = M_PI * i / rings;
      const int m =
          std::max(1, static_cast<int>(std::ceil(2 * M_PI * s.radius * std::sin(th) / spacing)));
      for (int k = 0; k < m; ++k) {
        const double ph = 2 * M_PI * k / m;
        const Eigen::Vector3d n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                                std::cos(th));
        addPoint(out, T, s.radius * n, n);
      }
    }
  }
}

Primitive toPrimitive(const Shape& s) {
  Primitive p;
  p.type = s.type;
  p.pose = s.pose;
  p.size = s.size;
  p.radius = s.radius;
  p.length = s.length;
  return p;
}

}  // namespace

CloudN::Ptr modelCloud(const std::vector<Shape>& shapes, double spacing, double merge_margin) {
  CloudN::Ptr out(new CloudN);
  if (spacing <= 0.0) return out;
  for (size_t i = 0; i < shapes.size(); ++i) {
    CloudN part;
    sampleShape(shapes[i], spacing, &part);
    for (const auto& pt : part) {
      const Eigen::Vector3d p(pt.x, pt.y, pt.z);
      bool hidden = false;
      for (size_t j = 0; j < shapes.size() && !hidden; ++j)
        if (j != i) hidden = insidePrimitive(toPrimitive(shapes[j]), p, merge_margin);
      if (!hidden) out->push_back(pt);
    }
  }
  out->width = static_cast<uint32_t>(out->size());
  out->height = 1;
  return out;
}

void shapeBounds(const std::vector<Shape>& shapes, Eigen::Vector3d* lo, Eigen::Vector3d* hi) {
  *lo = Eigen::Vector3d::Constant(1e9);
  *hi = Eigen::Vector3d::Constant(-1e9);
  for (const auto& s : shapes) {
    std::vector<Eigen::Vector3d> corners;
    Eigen::Vector3d half;
    if (s.type == Shape::BOX)
      half = s.size / 2;
    else if (s.type == Shape::CYLINDER)
      half = Eigen::Vector3d(s.radius, s.radius, s.length / 2);
    else
      half = Eigen::Vector3d::Constant(s.radius);
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d c((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(),
                              (k & 4 ? 1 : -1) * half.z());
      const Eigen::Vector3d w = s.pose * c;
      *lo = lo->cwiseMin(w);
      *hi = hi->cwiseMax(w);
    }
  }
  if (shapes.empty()) lo->setZero(), hi->setZero();
}

double shapeDiameter(const std::vector<Shape>& shapes) {
  Eigen::Vector3d lo, hi;
  shapeBounds(shapes, &lo, &hi);
  return (hi - lo).norm();
}

std::vector<Eigen::Matrix3d> cubeRotations() {
  std::vector<Eigen::Matrix3d> out;
  // Signed permutation matrices with determinant +1.
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int s = 0; s < 8; ++s) {
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) R(r, p[r]) = (s >> r) & 1 ? -1.0 : 1.0;
      if (R.determinant() > 0) out.push_back(R);
    }
  return out;
}

namespace {
bool mapsOntoItself(const CloudN::Ptr& model, const pcl::KdTreeFLANN<PointN>& tree,
                    const Eigen::Matrix3d& R, double tol) {
  std::vector<int> idx(1);
  std::vector<float> d2(1);
  for (const auto& pt : *model) {
    const Eigen::Vector3d q = R * Eigen::Vector3d(pt.x, pt.y, pt.z);
    PointN s;
    s.x = static_cast<float>(q.x());
    s.y = static_cast<float>(q.y());
    s.z = static_cast<float>(q.z());
    if (tree.nearestKSearch(s, 1, idx, d2) < 1 || d2[0] > tol * tol) return false;
  }
  return true;
}
}  // namespace

RestDirections restDirections(const std::vector<Shape>& shapes) {
  RestDirections out;
  auto add = [](std::vector<Eigen::Vector3d>* v, const Eigen::Vector3d& d) {
    for (const auto& e : *v)
      if (e.dot(d) > 1.0 - 1e-9) return;
    v->push_back(d);
  };
  for (const auto& s : shapes) {
    const Eigen::Matrix3d R = s.pose.linear();
    if (s.type == Shape::BOX) {
      for (int k = 0; k < 3; ++k) add(&out.fixed, R.col(k)), add(&out.fixed, -R.col(k));
    } else if (s.type == Shape::CYLINDER) {
      add(&out.fixed, R.col(2));
      add(&out.fixed, -R.col(2));
      bool known = false;
      for (const auto& a : out.across) known = known || std::abs(a.dot(R.col(2))) > 1.0 - 1e-9;
      if (!known) out.across.push_back(R.col(2));
    }
  }
  return out;
}

double nearestRestDirection(const RestDirections& rest, const Eigen::Vector3d& up,
                            Eigen::Vector3d* nearest) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& f : rest.fixed) {
    const double a = std::acos(std::max(-1.0, std::min(1.0, f.dot(up))));
    if (a < best) best = a, *nearest = f;
  }
  for (const auto& axis : rest.across) {
    const Eigen::Vector3d r = up - axis * axis.dot(up);
    if (r.norm() < 1e-9) continue;
    const double a = std::asin(std::min(1.0, std::abs(axis.dot(up))));
    if (a < best) best = a, *nearest = r.normalized();
  }
  return best;
}

Symmetries findSymmetries(const std::vector<Shape>& shapes, double tolerance) {
  Symmetries sym;
  CloudN::Ptr model = modelCloud(shapes, tolerance);
  if (model->empty()) return sym;
  pcl::KdTreeFLANN<PointN> tree;
  tree.setInputCloud(model);
  const double tol = 1.5 * tolerance;
  for (const auto& R : cubeRotations()) {
    if (R.isIdentity(1e-9)) continue;
    if (mapsOntoItself(model, tree, R, tol)) sym.discrete.emplace_back(R);
  }
  std::vector<Eigen::Vector3d> axes = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                       Eigen::Vector3d::UnitZ()};
  for (const auto& s : shapes)
    if (s.type == Shape::CYLINDER) axes.push_back(s.pose.linear().col(2));
  for (const auto& a : axes) {
    bool ok = true;
    for (double angle : {0.37, 1.1, 2.3}) {
      if (!mapsOntoItself(model, tree, Eigen::AngleAxisd(angle, a).toRotationMatrix(), tol)) {
        ok = false;
        break;
      }
    }
    if (ok) {
      sym.continuous_axis = a.normalized();
      break;
    }
  }
  return sym;
}

}  // namespace euroc_vision
