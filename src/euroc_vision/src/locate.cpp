#include "euroc_vision/locate.h"

#include <pcl/common/centroid.h>
#include <pcl/common/common.h>
#include <pcl/common/transforms.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/registration/sample_consensus_prerejective.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <flann/flann.hpp>
#include <limits>
#include <map>
#include <memory>
#include <mutex>

namespace euroc_vision {
namespace {

using Features = pcl::PointCloud<pcl::FPFHSignature33>;

// A seed's "sensor-facing part": model points whose normal is within ~60 degrees of the
// line of sight (grazing faces are seen poorly or not at all; counting them would pull
// the seed off the cluster, e.g. down the sides of a block seen from straight above).
constexpr double kSeedFacing = 0.5;

// EUROC_VISION_TIMING=1: stage times on stderr (for tuning; off by default).
struct StageTimer {
  bool on = std::getenv("EUROC_VISION_TIMING") != nullptr;
  std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
  void lap(const char* what) {
    if (!on) return;
    const auto now = std::chrono::steady_clock::now();
    std::fprintf(stderr, "  %-12s %.3f s\n", what, std::chrono::duration<double>(now - t).count());
    t = now;
  }
};

CloudN::Ptr withNormals(const CloudRGB& cloud, const Eigen::Vector3d& viewpoint, double radius) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
  xyz->reserve(cloud.size());
  for (const auto& p : cloud) xyz->emplace_back(p.x, p.y, p.z);
  pcl::PointCloud<pcl::Normal> normals;
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(2);
  ne.setInputCloud(xyz);
  ne.setRadiusSearch(radius);
  ne.setViewPoint(static_cast<float>(viewpoint.x()), static_cast<float>(viewpoint.y()),
                  static_cast<float>(viewpoint.z()));
  ne.compute(normals);
  CloudN::Ptr out(new CloudN);
  out->reserve(xyz->size());
  for (size_t i = 0; i < xyz->size(); ++i) {
    if (!std::isfinite(normals[i].normal_x)) continue;
    PointN p;
    p.x = (*xyz)[i].x;
    p.y = (*xyz)[i].y;
    p.z = (*xyz)[i].z;
    p.normal_x = normals[i].normal_x;
    p.normal_y = normals[i].normal_y;
    p.normal_z = normals[i].normal_z;
    p.curvature = normals[i].curvature;
    out->push_back(p);
  }
  out->width = static_cast<uint32_t>(out->size());
  out->height = 1;
  return out;
}

Features::Ptr fpfh(const CloudN::Ptr& cloud, double radius) {
  Features::Ptr f(new Features);
  pcl::FPFHEstimationOMP<PointN, PointN, pcl::FPFHSignature33> est(2);
  est.setInputCloud(cloud);
  est.setInputNormals(cloud);
  est.setRadiusSearch(radius);
  est.compute(*f);
  return f;
}

// Exact nearest neighbours in a fixed cloud, queried in batches: FLANN's single kd-tree
// without PCL's per-query conversions and its OpenMP region around every single search
// (the ICP's searches were most of a close look's time).
class NearestIndex {
 public:
  explicit NearestIndex(const CloudN& cloud) : xyz_(3 * cloud.size()) {
    for (size_t i = 0; i < cloud.size(); ++i) {
      xyz_[3 * i] = cloud[i].x;
      xyz_[3 * i + 1] = cloud[i].y;
      xyz_[3 * i + 2] = cloud[i].z;
    }
    if (cloud.empty()) return;
    index_.reset(new Index(flann::Matrix<float>(xyz_.data(), cloud.size(), 3),
                           flann::KDTreeSingleIndexParams(15)));
    index_->buildIndex();
  }
  // For each of `n` query points (xyz, 3 floats each): the index of the nearest point and
  // its squared distance (-1 and infinity for an empty cloud).
  void nearest(float* queries, size_t n, std::vector<int>* idx, std::vector<float>* d2) const {
    idx->assign(n, -1);
    d2->assign(n, std::numeric_limits<float>::infinity());
    if (!index_ || n == 0) return;
    flann::Matrix<float> q(queries, n, 3);
    flann::Matrix<int> mi(idx->data(), n, 1);
    flann::Matrix<float> md(d2->data(), n, 1);
    flann::SearchParams sp(-1, 0.0f, false);  // exact (unlimited checks)
    index_->knnSearch(q, mi, md, 1, sp);
  }

 private:
  using Index = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;
  std::vector<float> xyz_;
  std::unique_ptr<Index> index_;
};

struct Score {
  double inlier_ratio = 0.0, rmse = 0.0, fitness = 0.0, value = -1.0;
  // As inlier_ratio, but a point whose normal is too curved to tell (a noisy view) counts
  // by its distance alone: the found / not found decision (the ranking keeps the normals).
  double explained = 0.0;
};

// scene_obj: scene points in the object frame; model in the object frame.
Score score(const CloudN& scene_obj, const CloudN::Ptr& model, const NearestIndex& model_index,
            const Eigen::Vector3d& view_obj, double threshold, double unreliable_curvature = 1.0,
            double explain_threshold = 0.0) {
  const double et = std::max(threshold, explain_threshold);
  Score s;
  if (scene_obj.empty()) return s;
  std::vector<int> idx;
  std::vector<float> d2;
  std::vector<float> q(3 * scene_obj.size());
  for (size_t i = 0; i < scene_obj.size(); ++i)
    q[3 * i] = scene_obj[i].x, q[3 * i + 1] = scene_obj[i].y, q[3 * i + 2] = scene_obj[i].z;
  model_index.nearest(q.data(), scene_obj.size(), &idx, &d2);
  size_t inliers = 0, explained = 0;
  double sq = 0.0;
  for (size_t i = 0; i < scene_obj.size(); ++i) {
    const auto& p = scene_obj[i];
    if (idx[i] < 0 || d2[i] > et * et) continue;
    const auto& m = (*model)[idx[i]];
    const double dot = p.normal_x * m.normal_x + p.normal_y * m.normal_y + p.normal_z * m.normal_z;
    if (dot > 0.3 && d2[i] <= threshold * threshold) {
      ++inliers;
      sq += d2[i];
    }
    if (dot > 0.3 || p.curvature > unreliable_curvature) ++explained;
  }
  // Model points facing the viewpoint with a scene point near them.
  const NearestIndex scene_index(scene_obj);
  std::vector<float> front_pts;
  for (const auto& m : *model) {
    const Eigen::Vector3d p(m.x, m.y, m.z), n(m.normal_x, m.normal_y, m.normal_z);
    if (n.dot(view_obj - p) <= 0.0) continue;
    front_pts.insert(front_pts.end(), {m.x, m.y, m.z});
  }
  const size_t front = front_pts.size() / 3;
  scene_index.nearest(front_pts.data(), front, &idx, &d2);
  size_t seen = 0;
  for (size_t i = 0; i < front; ++i)
    if (idx[i] >= 0 && d2[i] <= 4 * threshold * threshold) ++seen;
  s.inlier_ratio = static_cast<double>(inliers) / scene_obj.size();
  s.explained = static_cast<double>(explained) / scene_obj.size();
  s.rmse = inliers ? std::sqrt(sq / inliers) : 0.0;
  s.fitness = front ? static_cast<double>(seen) / front : 0.0;
  s.value = s.inlier_ratio + 0.25 * s.fitness;
  return s;
}

// Point-to-point ICP of `scene` (in the object frame of the hypothesis) onto the model: per
// iteration each scene point pairs with its nearest model point within `max_distance`, and
// the rigid motion that best maps the pairs (Umeyama, no scale) is applied. Stops after
// `iterations`, when a step moves less than ~0.03 mm and ~0.03 degrees, or when the pairs'
// mean squared distance changes by less than 1e-5 of itself (PCL's ICP criteria as refine
// set them). Returns the motion (scene -> model); false with fewer than 3 pairs.
bool icpPointToPoint(const CloudN& scene, const CloudN& model, const NearestIndex& index,
                     double max_distance, int iterations, Eigen::Isometry3d* out) {
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  const size_t n = scene.size();
  std::vector<float> q(3 * n);
  std::vector<int> idx;
  std::vector<float> d2;
  const float md2 = static_cast<float>(max_distance * max_distance);
  double prev_mse = -1.0;
  bool any = false;
  for (int it = 0; it < iterations; ++it) {
    const Eigen::Matrix3f R = D.linear().cast<float>();
    const Eigen::Vector3f t = D.translation().cast<float>();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f p = R * Eigen::Vector3f(scene[i].x, scene[i].y, scene[i].z) + t;
      q[3 * i] = p.x(), q[3 * i + 1] = p.y(), q[3 * i + 2] = p.z();
    }
    index.nearest(q.data(), n, &idx, &d2);
    Eigen::Matrix3Xd src(3, n), dst(3, n);
    int m = 0;
    double sq = 0.0;
    for (size_t i = 0; i < n; ++i) {
      if (idx[i] < 0 || d2[i] > md2) continue;
      const auto& t2 = model[idx[i]];
      src.col(m) = Eigen::Vector3d(q[3 * i], q[3 * i + 1], q[3 * i + 2]);
      dst.col(m) = Eigen::Vector3d(t2.x, t2.y, t2.z);
      sq += d2[i];
      ++m;
    }
    if (m < 3) return any ? (*out = D, true) : false;
    const Eigen::Matrix4d S = Eigen::umeyama(src.leftCols(m), dst.leftCols(m), false);
    if (!S.allFinite()) return any ? (*out = D, true) : false;
    Eigen::Isometry3d step(S);
    D = step * D;
    any = true;
    const double mse = sq / m;
    const double cos_angle = 0.5 * (step.linear().trace() - 1.0);
    if (cos_angle >= 1.0 - 1e-7 && step.translation().squaredNorm() <= 1e-9) break;
    if (prev_mse >= 0.0 && std::abs(mse - prev_mse) <= 1e-5 * prev_mse) break;
    if (mse <= 1e-12) break;
    prev_mse = mse;
  }
  *out = D;
  return any;
}

// ICP of the scene (moved into the object frame by the hypothesis) onto the model; returns
// the refined object pose in the world. `model_index`: the model's nearest-point index,
// built once per model (not once per ICP run).
Eigen::Isometry3d refine(const CloudN::Ptr& scene, const CloudN::Ptr& model,
                         const NearestIndex& model_index, const Eigen::Isometry3d& T_world_obj,
                         const LocateParams& params, const std::vector<double>& distances) {
  Eigen::Isometry3d T = T_world_obj;
  for (double dist : distances) {
    CloudN moved;
    pcl::transformPointCloudWithNormals(*scene, moved, T.inverse().matrix().cast<float>());
    Eigen::Isometry3d D;
    if (!icpPointToPoint(moved, *model, model_index, dist, params.icp_iterations, &D)) continue;
    // D maps (T^-1 * scene) onto the model: the object pose becomes T * D^-1.
    T = T * D.inverse();
  }
  Eigen::Quaterniond q(T.linear());
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

// FPFH of model clouds, computed once per (cloud, radius): the model of an object is the
// same at every call.
Features::Ptr cachedModelFeatures(const CloudN::Ptr& model, double radius) {
  static std::mutex mutex;
  static std::map<std::pair<size_t, std::pair<double, double>>, Features::Ptr> cache;
  double sum = radius;
  for (const auto& p : *model) sum += 0.37 * p.x + 0.59 * p.y + 0.71 * p.z + 0.13 * p.normal_x;
  const auto key = std::make_pair(model->size(), std::make_pair(sum, radius));
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  if (cache.size() > 64) cache.clear();
  Features::Ptr f = fpfh(model, radius);
  cache[key] = f;
  return f;
}

// Principal axis (unit) of points, with the ratio of its variance to the next one's.
Eigen::Vector3d principalAxis(const std::vector<Eigen::Vector3d>& pts, double* elongation,
                              Eigen::Vector3d* mean) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const auto& p : pts) m += p;
  m /= std::max<size_t>(1, pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) C += (p - m) * (p - m).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  *elongation = ev(1) > 1e-12 ? ev(2) / ev(1) : 1e9;
  if (mean) *mean = m;
  return es.eigenvectors().col(2);
}

// Seeds for elongated objects seen in part (a handle whose far end is out of view, a
// cylinder lying down): the model's long axis on the cluster's, both ways, turned about it
// in quarter turns (the first keeping the object's z as near world z as it can), and slid
// along it so that the model's near end, far end or middle meets the cluster's.
std::vector<Eigen::Isometry3d> axisSeeds(const CloudN& coarse, const CloudN& scene,
                                         const Eigen::Vector3d& viewpoint) {
  std::vector<Eigen::Isometry3d> out;
  std::vector<Eigen::Vector3d> mp, sp;
  for (const auto& p : coarse) mp.emplace_back(p.x, p.y, p.z);
  for (const auto& p : scene) sp.emplace_back(p.x, p.y, p.z);
  double me = 0.0, se = 0.0;
  Eigen::Vector3d scene_mean;
  const Eigen::Vector3d am = principalAxis(mp, &me, nullptr);
  const Eigen::Vector3d as = principalAxis(sp, &se, &scene_mean);
  if (me < 1.3 || se < 1.3) return out;  // not elongated enough to have an axis
  auto extent = [](const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& a, double* lo,
                   double* hi) {
    *lo = 1e9;
    *hi = -1e9;
    for (const auto& p : pts) {
      const double t = a.dot(p);
      *lo = std::min(*lo, t);
      *hi = std::max(*hi, t);
    }
  };
  double slo, shi;
  extent(sp, as, &slo, &shi);
  const Eigen::Vector3d view_dir = (scene_mean - viewpoint).normalized();
  for (const double sign : {1.0, -1.0}) {
    const Eigen::Vector3d target = sign * as;
    const Eigen::Matrix3d R0 = Eigen::Quaterniond::FromTwoVectors(am, target).toRotationMatrix();
    // The turn about the axis that brings the object's z nearest to world z.
    const Eigen::Vector3d z = R0 * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ() - target * target.z();
    const Eigen::Vector3d zp = z - target * target.dot(z);
    double phi0 = 0.0;
    if (up.norm() > 1e-6 && zp.norm() > 1e-6)
      phi0 = std::atan2(target.dot(zp.cross(up)), zp.dot(up));
    for (int k = 0; k < 4; ++k) {
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(phi0 + k * M_PI / 2, target).toRotationMatrix() * R0;
      // The model's part that faces the sensor, rotated (origin at the object origin).
      std::vector<Eigen::Vector3d> front;
      for (const auto& m : coarse) {
        const Eigen::Vector3d n = R * Eigen::Vector3d(m.normal_x, m.normal_y, m.normal_z);
        if (n.dot(-view_dir) >= kSeedFacing) front.push_back(R * Eigen::Vector3d(m.x, m.y, m.z));
      }
      if (front.empty()) continue;
      Eigen::Vector3d fc = Eigen::Vector3d::Zero();
      for (const auto& f : front) fc += f;
      fc /= static_cast<double>(front.size());
      double flo, fhi;
      extent(front, as, &flo, &fhi);
      // Across the axis: the front part's centroid on the cluster's; along it: three ways.
      const Eigen::Vector3d across = (scene_mean - fc) - as * as.dot(scene_mean - fc);
      std::vector<double> shifts{slo - flo, shi - fhi, 0.5 * (slo + shi) - 0.5 * (flo + fhi)};
      for (size_t i = 0; i < shifts.size(); ++i) {
        bool dup = false;
        for (size_t j = 0; j < i; ++j) dup = dup || std::abs(shifts[i] - shifts[j]) < 0.01;
        if (dup) continue;
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = R;
        T.translation() = across + as * shifts[i];
        out.push_back(T);
      }
    }
  }
  return out;
}

// The lowest point of the model at pose T above the plane n . x + d = 0 (m; negative: below).
double lowestAbove(const CloudN& model, const Eigen::Isometry3d& T, const Eigen::Vector3d& n,
                   double d) {
  double low = std::numeric_limits<double>::infinity();
  for (const auto& m : model) low = std::min(low, n.dot(T * Eigen::Vector3d(m.x, m.y, m.z)) + d);
  return low;
}

// The pose T0 set upright on the support plane of `params` (the rest direction of the shape
// nearest to the plane's normal turned onto it, about the cluster's centroid) and refitted
// by a point-to-point ICP of `dense` (world) onto `icp_model` whose rotations are turns about
// the normal only (the pairs' 2D Procrustes across it, the translation from their centroids).
// False (with the reason) when no rest direction is within rest_snap_angle of the normal or
// the refitted pose's lowest point is not within rest_contact_distance of the plane.
bool restOnSupport(const CloudN& dense, const CloudN& icp_model, const NearestIndex& icp_index,
                   const RestDirections& rest, const Eigen::Isometry3d& T0,
                   const LocateParams& params, Eigen::Isometry3d* out, std::string* why) {
  const Eigen::Vector3d n = params.support_normal.normalized();
  const double d = params.support_offset / params.support_normal.norm();
  Eigen::Vector3d r;
  const Eigen::Vector3d up = T0.linear().transpose() * n;
  const double tilt = nearestRestDirection(rest, up, &r);
  if (!(tilt <= params.rest_snap_angle)) {
    *why = "tilted " + std::to_string(tilt * 180.0 / M_PI) + " deg from resting";
    return false;
  }
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : dense) c += Eigen::Vector3d(p.x, p.y, p.z);
  c /= static_cast<double>(std::max<size_t>(1, dense.size()));
  // Q maps r onto up (object frame): R0 Q has r along n.
  const Eigen::Matrix3d turn = T0.linear() *
                               Eigen::Quaterniond::FromTwoVectors(r, up).toRotationMatrix() *
                               T0.linear().transpose();
  Eigen::Isometry3d T = T0;
  T.linear() = turn * T0.linear();
  T.translation() = c + turn * (T0.translation() - c);
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  const size_t count = dense.size();
  std::vector<float> q(3 * count);
  std::vector<int> idx;
  std::vector<float> d2;
  for (const double dist : {params.icp_max_correspondence / 2, params.icp_max_correspondence / 4}) {
    const float md2 = static_cast<float>(dist * dist);
    for (int it = 0; it < params.rest_iterations; ++it) {
      const Eigen::Isometry3d Ti = T.inverse();
      for (size_t i = 0; i < count; ++i) {
        const Eigen::Vector3d o = Ti * Eigen::Vector3d(dense[i].x, dense[i].y, dense[i].z);
        q[3 * i] = static_cast<float>(o.x()), q[3 * i + 1] = static_cast<float>(o.y());
        q[3 * i + 2] = static_cast<float>(o.z());
      }
      icp_index.nearest(q.data(), count, &idx, &d2);
      std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> pairs;  // (model, scene), world
      for (size_t i = 0; i < count; ++i) {
        if (idx[i] < 0 || d2[i] > md2) continue;
        const auto& m = icp_model[idx[i]];
        pairs.emplace_back(T * Eigen::Vector3d(m.x, m.y, m.z),
                           Eigen::Vector3d(dense[i].x, dense[i].y, dense[i].z));
      }
      if (pairs.size() < 3) break;
      Eigen::Vector3d cm = Eigen::Vector3d::Zero(), cs = Eigen::Vector3d::Zero();
      for (const auto& pr : pairs) cm += pr.first, cs += pr.second;
      cm /= static_cast<double>(pairs.size());
      cs /= static_cast<double>(pairs.size());
      double sdot = 0.0, scross = 0.0;
      for (const auto& pr : pairs) {
        const Eigen::Vector2d a((pr.first - cm).dot(e1), (pr.first - cm).dot(e2));
        const Eigen::Vector2d b((pr.second - cs).dot(e1), (pr.second - cs).dot(e2));
        sdot += a.dot(b);
        scross += a.x() * b.y() - a.y() * b.x();
      }
      const double angle = std::atan2(scross, sdot);
      Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
      step.linear() = Eigen::AngleAxisd(angle, n).toRotationMatrix();
      const Eigen::Vector3d shift = cs - step.linear() * cm;
      step.translation() = shift;
      T = step * T;
      if (std::abs(angle) < 1e-6 && shift.norm() < 1e-7) break;
    }
  }
  const double low = lowestAbove(icp_model, T, n, d);
  if (!(std::abs(low) <= params.rest_contact_distance)) {
    *why = "lowest point " + std::to_string(low * 1000.0) + " mm from the plane";
    return false;
  }
  *out = T;
  return true;
}

}  // namespace

LocateParams defaultLocateParams(bool tcp) {
  LocateParams l;
  l.leaf = tcp ? 0.003 : 0.005;
  l.cluster_tolerance = tcp ? 0.006 : 0.015;
  l.min_cluster_points = tcp ? 40 : 15;
  l.size_tolerance = tcp ? 0.02 : 0.04;
  l.normal_radius = tcp ? 0.008 : 0.02;
  l.feature_radius = tcp ? 0.02 : 0.04;
  l.max_correspondence = tcp ? 0.006 : 0.015;
  l.icp_max_correspondence = tcp ? 0.012 : 0.03;
  l.inlier_threshold = tcp ? 0.003 : 0.01;
  l.min_inlier_ratio = 0.6;
  l.ransac_iterations = 3000;
  l.yaw_seeds = 8;
  l.feature_spacing = tcp ? 0.004 : 0.006;
  l.model_spacing = 0.002;
  // The close looks' ICP against a 1 mm model, 20 iterations (offline on the 168 clouds of
  // the last bench: close-range angles relative to the TCP worst 5.2 -> 2.1 deg, a cube's
  // yaw no longer locked to the voxel lattice); the scene views' against the 2 mm one.
  l.icp_model_spacing = tcp ? 0.001 : 0.002;
  l.icp_iterations = tcp ? 20 : 40;
  // The scene views' clouds (5 mm leaf, their error ~1 cm from the calibration) need fewer
  // dense points and seeds than the close looks: on the scene clouds of three scenes
  // (offline, locate_offline) 0.61 -> 0.36 s median with the same errors.
  l.max_dense_points = tcp ? 1500 : 600;
  l.seed_keep = tcp ? 10 : 5;
  // The scene views' outline along the table's normal blurs with their depth noise along the
  // oblique rays: offline on the scene clouds of the last bench, without it median 0.95 ->
  // 1.04 deg but worst 5.8 -> 4.3 (no calibration errors).
  l.rest_outline = tcp;
  return l;
}

double clusterDiameter(const CloudRGB& c) {
  if (c.empty()) return 0.0;
  // Two sweeps: the point farthest from the centroid, then the point farthest from it.
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  for (const auto& p : c) centroid += p.getVector3fMap();
  centroid /= static_cast<float>(c.size());
  auto farthest = [&c](const Eigen::Vector3f& from) {
    Eigen::Vector3f best = from;
    float d = -1.0f;
    for (const auto& p : c) {
      const float e = (p.getVector3fMap() - from).squaredNorm();
      if (e > d) d = e, best = p.getVector3fMap();
    }
    return best;
  };
  const Eigen::Vector3f a = farthest(centroid);
  return (farthest(a) - a).norm();
}

std::vector<CloudRGB::Ptr> euclideanClusters(const CloudRGB& cloud, double tolerance,
                                             int min_points) {
  std::vector<CloudRGB::Ptr> out;
  if (cloud.empty()) return out;
  CloudRGB::Ptr src(new CloudRGB(cloud));
  pcl::search::KdTree<PointRGB>::Ptr tree(new pcl::search::KdTree<PointRGB>);
  tree->setInputCloud(src);
  std::vector<pcl::PointIndices> clusters;
  pcl::EuclideanClusterExtraction<PointRGB> ec;
  ec.setClusterTolerance(tolerance);
  ec.setMinClusterSize(std::max(1, min_points));
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(src);
  ec.extract(clusters);
  for (const auto& c : clusters) {
    CloudRGB::Ptr part(new CloudRGB);
    for (int i : c.indices) part->push_back((*src)[i]);
    part->width = static_cast<uint32_t>(part->size());
    part->height = 1;
    out.push_back(part);
  }
  return out;
}

// The pose turned about the line of sight (and shifted across it) so that the cluster, seen
// along that line, and the model's sensor-facing side have the same outline: a 2D
// point-to-point ICP both ways in the plane across the line of sight, where the depth noise
// (along the rays) does not reach. With one face seen (a cube from straight above) the 3D
// ICP weighs the face's outline little against its depth noise and leaves the yaw a few
// degrees off. A turn about the line of sight keeps it in the object frame, so the model's
// projection is made once. `shift_mode` (LocateParams::outline_shift): 0 turns about the
// object origin only, 1 shifts across the line of sight too, 2 shifts while it searches and
// returns the turn alone; `along` (non-zero) projects along it instead of the line of sight.
Eigen::Isometry3d refineOutline(const CloudN& scene, const CloudN& model,
                                const Eigen::Isometry3d& T0, const Eigen::Vector3d& viewpoint,
                                double max_distance, int iterations, int shift_mode,
                                const Eigen::Vector3d& along = Eigen::Vector3d::Zero()) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : scene) c += Eigen::Vector3d(p.x, p.y, p.z);
  c /= static_cast<double>(scene.size());
  // Projected along the line of sight, or along `along` (the turn then keeps that axis).
  const Eigen::Vector3d v =
      along.norm() > 0.5 ? Eigen::Vector3d(along.normalized()) : (c - viewpoint).normalized();
  const Eigen::Vector3d e1 = v.unitOrthogonal(), e2 = v.cross(e1);
  const Eigen::Matrix3d R0 = T0.linear();
  const Eigen::Vector3d vo = R0.transpose() * v, f1 = vo.unitOrthogonal(), f2 = vo.cross(f1);
  auto cloud2 = [](const std::vector<Eigen::Vector2d>& pts) {
    CloudN out;
    out.resize(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      out[i].x = static_cast<float>(pts[i].x());
      out[i].y = static_cast<float>(pts[i].y());
      out[i].z = 0.0f;
    }
    return out;
  };
  std::vector<Eigen::Vector2d> a2, b2;  // model (object plane), cluster (world plane)
  for (const auto& m : model) {
    if (Eigen::Vector3d(m.normal_x, m.normal_y, m.normal_z).dot(-vo) <= 0.0) continue;
    const Eigen::Vector3d q(m.x, m.y, m.z);
    a2.emplace_back(q.dot(f1), q.dot(f2));
  }
  for (const auto& p : scene) {
    const Eigen::Vector3d w = Eigen::Vector3d(p.x, p.y, p.z) - c;
    b2.emplace_back(w.dot(e1), w.dot(e2));
  }
  if (a2.size() < 10 || b2.size() < 10) return T0;
  const NearestIndex ta(cloud2(a2)), tb(cloud2(b2));
  // object plane -> world plane: q -> R2 q + t2
  Eigen::Matrix2d R2;
  R2 << (R0 * f1).dot(e1), (R0 * f2).dot(e1), (R0 * f1).dot(e2), (R0 * f2).dot(e2);
  const Eigen::Vector3d o0 = T0.translation() - c;
  Eigen::Vector2d t2(o0.dot(e1), o0.dot(e2));
  const double angle0 = std::atan2(R2(1, 0), R2(0, 0));
  const Eigen::Vector2d t0 = t2;
  const bool shift = shift_mode != 0;
  double angle = angle0;
  std::vector<int> idx;
  std::vector<float> d2;
  const float md2 = static_cast<float>(max_distance * max_distance);
  std::vector<float> qa(3 * a2.size(), 0.0f), qb(3 * b2.size(), 0.0f);
  for (int it = 0; it < iterations; ++it) {
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;  // (object, world)
    for (size_t i = 0; i < a2.size(); ++i) {
      const Eigen::Vector2d w = R2 * a2[i] + t2;
      qa[3 * i] = static_cast<float>(w.x()), qa[3 * i + 1] = static_cast<float>(w.y());
    }
    tb.nearest(qa.data(), a2.size(), &idx, &d2);
    for (size_t i = 0; i < a2.size(); ++i)
      if (idx[i] >= 0 && d2[i] <= md2) pairs.emplace_back(a2[i], b2[idx[i]]);
    for (size_t i = 0; i < b2.size(); ++i) {
      const Eigen::Vector2d o = R2.transpose() * (b2[i] - t2);
      qb[3 * i] = static_cast<float>(o.x()), qb[3 * i + 1] = static_cast<float>(o.y());
    }
    ta.nearest(qb.data(), b2.size(), &idx, &d2);
    for (size_t i = 0; i < b2.size(); ++i)
      if (idx[i] >= 0 && d2[i] <= md2) pairs.emplace_back(a2[idx[i]], b2[i]);
    if (pairs.size() < 10) return T0;
    Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
    for (const auto& pr : pairs) ma += pr.first, mb += pr.second;
    ma /= static_cast<double>(pairs.size());
    mb /= static_cast<double>(pairs.size());
    if (!shift) ma.setZero(), mb = t2;  // turn about the object origin only
    double sxx = 0.0, sxy = 0.0;
    for (const auto& pr : pairs) {
      const Eigen::Vector2d x = pr.first - ma, y = pr.second - mb;
      sxx += x.dot(y);
      sxy += x.x() * y.y() - x.y() * y.x();
    }
    const double next = std::atan2(sxy, sxx);
    R2 << std::cos(next), -std::sin(next), std::sin(next), std::cos(next);
    const Eigen::Vector2d t_next = shift ? Eigen::Vector2d(mb - R2 * ma) : t2;
    const bool done = std::abs(next - angle) < 1e-5 && (t_next - t2).norm() < 1e-6;
    angle = next;
    t2 = t_next;
    if (done) break;
  }
  if (shift_mode == 2) t2 = t0;  // the turn found with the shift, about the object origin
  Eigen::Isometry3d T = T0;
  T.linear() = Eigen::AngleAxisd(angle - angle0, v).toRotationMatrix() * R0;
  T.translation() = c + t2.x() * e1 + t2.y() * e2 + o0.dot(v) * v;
  return T;
}

LocateResult alignModel(const CloudN& coarse_in, const CloudN& model_in, const CloudN& icp_in,
                        const CloudRGB& cluster, const Eigen::Vector3d& viewpoint,
                        const LocateParams& params, const RestDirections* rest) {
  LocateResult res;
  res.point_count = cluster.size();
  if (model_in.empty() || coarse_in.empty() || icp_in.empty() || cluster.size() < 3) {
    res.message = "empty model or cluster";
    return res;
  }
  StageTimer timer;
  CloudN::Ptr model(new CloudN(model_in));
  CloudN::Ptr coarse(new CloudN(coarse_in));
  CloudN::Ptr icp_model(new CloudN(icp_in));
  CloudN::Ptr scene = withNormals(cluster, viewpoint, params.normal_radius);
  timer.lap("normals");
  if (scene->size() < 3) {
    res.message = "no normals on the cluster";
    return res;
  }
  // Features on a sparser copy of the scene (as sparse as the coarse model).
  CloudN::Ptr sparse(new CloudN);
  {
    pcl::VoxelGrid<PointN> grid;
    grid.setInputCloud(scene);
    const float s = static_cast<float>(params.feature_spacing);
    grid.setLeafSize(s, s, s);
    grid.filter(*sparse);
    for (auto& p : *sparse) {
      const Eigen::Vector3f n(p.normal_x, p.normal_y, p.normal_z);
      const float len = n.norm();
      if (len > 0) p.normal_x /= len, p.normal_y /= len, p.normal_z /= len;
    }
  }
  const NearestIndex model_index(*model);

  Eigen::Vector4f c4;
  pcl::compute3DCentroid(*scene, c4);
  const Eigen::Vector3d centroid = c4.head<3>().cast<double>();
  // Seeds: upright, turned about z, placed so that the centroid of the model's part that
  // faces the sensor lies on the cluster's centroid; and for elongated shapes, the model's
  // long axis on the cluster's (axisSeeds).
  std::vector<Eigen::Isometry3d> hypotheses;
  const Eigen::Vector3d view_dir = (centroid - viewpoint).normalized();
  const int seeds = std::max(0, params.yaw_seeds);
  for (int k = 0; k < seeds; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() =
        Eigen::AngleAxisd(2 * M_PI * k / seeds, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Vector3d front = Eigen::Vector3d::Zero();
    size_t n = 0;
    for (const auto& m : *coarse) {
      const Eigen::Vector3d nrm = T.linear() * Eigen::Vector3d(m.normal_x, m.normal_y, m.normal_z);
      if (nrm.dot(-view_dir) < kSeedFacing) continue;
      front += T.linear() * Eigen::Vector3d(m.x, m.y, m.z);
      ++n;
    }
    if (n == 0) continue;
    T.translation() = centroid - front / static_cast<double>(n);
    hypotheses.push_back(T);
  }
  if (params.box_yaw_seeds) {
    // The yaw at which the cluster's footprint has the smallest axis-aligned rectangle
    // (a box's edges, a handle's bar), in four quarter turns: a box seen from above is
    // pinned in yaw by a few side points only, and ICP from 22.5 degrees off stops short.
    double best_area = 1e18, best_yaw = 0.0;
    for (int k = 0; k < 90; ++k) {
      const double a = k * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
      double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
      for (const auto& p : *sparse) {
        const double x = c * p.x + s * p.y, y = -s * p.x + c * p.y;
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
      if ((x1 - x0) * (y1 - y0) < best_area) best_area = (x1 - x0) * (y1 - y0), best_yaw = a;
    }
    for (int k = 0; k < 4; ++k) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() =
          Eigen::AngleAxisd(best_yaw + k * M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      Eigen::Vector3d front = Eigen::Vector3d::Zero();
      size_t n = 0;
      for (const auto& m : *coarse) {
        const Eigen::Vector3d nrm =
            T.linear() * Eigen::Vector3d(m.normal_x, m.normal_y, m.normal_z);
        if (nrm.dot(-view_dir) < kSeedFacing) continue;
        front += T.linear() * Eigen::Vector3d(m.x, m.y, m.z);
        ++n;
      }
      if (n == 0) continue;
      T.translation() = centroid - front / static_cast<double>(n);
      hypotheses.push_back(T);
    }
  }
  if (params.axis_seeds)
    for (const auto& T : axisSeeds(*coarse, *sparse, viewpoint)) hypotheses.push_back(T);
  timer.lap("seeds");

  // Every hypothesis refined on the sparse clouds; the best ones refined densely.
  const NearestIndex coarse_index(*coarse);
  const NearestIndex icp_index(*icp_model);
  const double coarse_threshold = std::max(params.inlier_threshold, params.feature_spacing);
  std::vector<std::pair<Score, Eigen::Isometry3d>> ranked;
  // The coarse ICP runs on at most max_icp_points of the sparse scene, with half the
  // iterations: it only has to bring a hypothesis into the basin of the dense stage.
  CloudN::Ptr thin(new CloudN);
  {
    const size_t step = std::max<size_t>(
        1, (sparse->size() + params.max_icp_points - 1) / std::max(1, params.max_icp_points));
    for (size_t i = 0; i < sparse->size(); i += step) thin->push_back((*sparse)[i]);
  }
  LocateParams coarse_params = params;
  coarse_params.icp_iterations = std::max(5, params.icp_iterations / 2);
  auto coarseFit = [&](const Eigen::Isometry3d& h) {
    const Eigen::Isometry3d T =
        refine(thin, icp_model, icp_index, h, coarse_params, {params.icp_max_correspondence});
    CloudN obj;
    pcl::transformPointCloudWithNormals(*sparse, obj, T.inverse().matrix().cast<float>());
    ranked.emplace_back(score(obj, coarse, coarse_index, T.inverse() * viewpoint, coarse_threshold,
                              params.unreliable_normal_curvature, params.decision_threshold),
                        T);
  };
  // Many seeds: only the most promising (scored as they are, with a loose threshold, on the
  // thinned scene) go through the coarse ICP.
  if (params.seed_keep > 0 && static_cast<int>(hypotheses.size()) > params.seed_keep) {
    std::vector<std::pair<double, size_t>> pre;
    for (size_t i = 0; i < hypotheses.size(); ++i) {
      CloudN obj;
      pcl::transformPointCloudWithNormals(*thin, obj,
                                          hypotheses[i].inverse().matrix().cast<float>());
      pre.emplace_back(score(obj, coarse, coarse_index, hypotheses[i].inverse() * viewpoint,
                             params.icp_max_correspondence)
                           .value,
                       i);
    }
    std::sort(pre.begin(), pre.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<Eigen::Isometry3d> kept;
    for (int i = 0; i < params.seed_keep; ++i) kept.push_back(hypotheses[pre[i].second]);
    hypotheses.swap(kept);
    timer.lap("seed prescore");
  }
  for (const auto& h : hypotheses) coarseFit(h);
  auto bestCoarse = [&ranked]() {
    Score b;
    for (const auto& r : ranked)
      if (r.first.value > b.value) b = r.first;
    return b;
  };
  timer.lap("seed icp");
  // FPFH + prerejective RANSAC (model -> scene): one more hypothesis, coarse-fitted.
  bool ransac_done = false;
  auto ransac = [&]() {
    ransac_done = true;
    Features::Ptr fm = cachedModelFeatures(coarse, params.feature_radius);
    Features::Ptr fs = fpfh(sparse, params.feature_radius);
    pcl::SampleConsensusPrerejective<PointN, PointN, pcl::FPFHSignature33> sac;
    sac.setInputSource(coarse);
    sac.setSourceFeatures(fm);
    sac.setInputTarget(sparse);
    sac.setTargetFeatures(fs);
    sac.setMaximumIterations(params.ransac_iterations);
    sac.setNumberOfSamples(params.ransac_samples);
    sac.setCorrespondenceRandomness(params.ransac_randomness);
    sac.setSimilarityThreshold(static_cast<float>(params.ransac_similarity));
    sac.setMaxCorrespondenceDistance(params.max_correspondence);
    sac.setInlierFraction(0.15f);
    std::srand(params.seed);
    CloudN aligned;
    sac.align(aligned);
    const bool ok = sac.hasConverged();
    if (ok) coarseFit(Eigen::Isometry3d(sac.getFinalTransformation().cast<double>()));
    timer.lap("ransac");
    return ok;
  };
  auto good = [&params](const Score& sc) {
    return sc.explained >= params.seed_accept_inliers && sc.fitness >= params.seed_accept_fitness;
  };
  // Coarse-to-fine: RANSAC only when no seed fits well (coarse here, dense below).
  if (!good(bestCoarse())) ransac();
  // The dense ICP on at most max_dense_points of the scene (all of them are scored).
  CloudN::Ptr dense = scene;
  if (params.max_dense_points > 0 && static_cast<int>(scene->size()) > params.max_dense_points) {
    dense.reset(new CloudN);
    const double step = static_cast<double>(scene->size()) / params.max_dense_points;
    for (double i = 0; i < scene->size(); i += step)
      dense->push_back((*scene)[static_cast<size_t>(i)]);
  }
  Score best;
  Eigen::Isometry3d best_T = Eigen::Isometry3d::Identity();
  // The ranking score of a pose: the whole cluster against the dense model.
  auto rankAt = [&](const Eigen::Isometry3d& T) {
    CloudN obj;
    pcl::transformPointCloudWithNormals(*scene, obj, T.inverse().matrix().cast<float>());
    return score(obj, model, model_index, T.inverse() * viewpoint, params.inlier_threshold,
                 params.unreliable_normal_curvature, params.decision_threshold);
  };
  auto denseStage = [&](std::vector<std::pair<Score, Eigen::Isometry3d>> cands) {
    std::sort(cands.begin(), cands.end(),
              [](const auto& a, const auto& b) { return a.first.value > b.first.value; });
    // The best, and the runner-up only when it scored about as well.
    if (cands.size() > 1 && cands[1].first.value < cands[0].first.value - params.dense_margin)
      cands.resize(1);
    if (cands.size() > 2) cands.resize(2);
    for (const auto& h : cands) {
      const Eigen::Isometry3d T =
          refine(dense, icp_model, icp_index, h.second, params,
                 {params.icp_max_correspondence / 2, params.icp_max_correspondence / 4});
      const Score sc = rankAt(T);
      if (sc.value > best.value) {
        best = sc;
        best_T = T;
      }
    }
  };
  denseStage(ranked);
  // A seed that looked good coarsely but not densely: RANSAC's hypothesis after all.
  if (!good(best) && !ransac_done) {
    const size_t before = ranked.size();
    if (ransac()) denseStage({ranked.begin() + before, ranked.end()});
  }
  timer.lap("dense icp");
  // Upright on the support plane (restOnSupport), kept if the score holds.
  bool rested = false;
  if (rest != nullptr && params.support_normal.norm() > 0.5 && best.value >= 0.0) {
    Eigen::Isometry3d T;
    if (restOnSupport(*dense, *icp_model, icp_index, *rest, best_T, params, &T, &res.rest_note)) {
      const Score sc = rankAt(T);
      if (sc.value >= best.value - params.rest_score_margin) {
        best = sc;
        best_T = T;
        rested = true;
      } else {
        res.rest_note = "upright the score drops " + std::to_string(best.value - sc.value);
      }
    }
    timer.lap("rest");
  }
  // The outline across the line of sight (see refineOutline), kept if the 3D score holds.
  // Only where one face is seen (the cluster's normals about along the line of sight):
  // where side faces show, the 3D ICP has them to pin the turn, and the outline, lopsided
  // by them, does worse (a puzzle part 0.4 -> 2.9 deg offline).
  auto oneFace = [&]() {
    size_t facing = 0;
    for (const auto& p : *scene) {
      const Eigen::Vector3d to_view = (viewpoint - Eigen::Vector3d(p.x, p.y, p.z)).normalized();
      if (Eigen::Vector3d(p.normal_x, p.normal_y, p.normal_z).dot(to_view) >=
          params.outline_face_cos)
        ++facing;
    }
    return facing >= params.outline_face_share * static_cast<double>(scene->size());
  };
  if (params.outline_iterations > 0 && best.value >= 0.0 &&
      ((rested && params.rest_outline) || oneFace())) {
    const Eigen::Isometry3d T =
        refineOutline(*scene, *model, best_T, viewpoint, params.outline_max_distance,
                      params.outline_iterations, params.outline_shift,
                      rested ? Eigen::Vector3d(-params.support_normal) : Eigen::Vector3d::Zero());
    const Score sc = rankAt(T);
    if (sc.value >= best.value - params.outline_score_margin) {
      best = sc;
      best_T = T;
    }
    timer.lap("outline");
  }
  res.pose = best_T;
  res.rested = rested;
  // The decision on the chosen pose: at the view's own noise (decision_threshold), with the
  // points whose normals cannot tell counted by distance. The ranking above keeps the tight
  // inlier_threshold and the normals: a wide band ranks tilted fits of a noisy face alike.
  Score decision = best;
  if (best.value >= 0.0) {
    CloudN obj;
    pcl::transformPointCloudWithNormals(*scene, obj, best_T.inverse().matrix().cast<float>());
    decision = score(obj, model, model_index, best_T.inverse() * viewpoint,
                     std::max(params.inlier_threshold, params.decision_threshold),
                     params.unreliable_normal_curvature);
  }
  res.inlier_ratio = decision.explained;
  res.fitness = decision.fitness;
  res.rmse = decision.rmse;
  if (best.value < 0.0 || decision.explained < params.min_inlier_ratio) {
    res.status = LocateResult::NOT_FOUND;
    res.message = "best fit explains only " + std::to_string(decision.explained) +
                  " of the cluster's points (fitness " + std::to_string(decision.fitness) + ")";
  } else if (decision.fitness < params.min_fitness) {
    // The cluster lies on the model, but the model's visible side is mostly unseen: the
    // pose is not pinned down (a part seen alone fits in several places).
    res.status = LocateResult::AMBIGUOUS;
    res.message = "fitness " + std::to_string(decision.fitness) + " < " +
                  std::to_string(params.min_fitness) + ": too little of the object seen";
  } else {
    res.status = LocateResult::FOUND;
  }
  return res;
}

LocateResult locateObject(const CloudRGB& color_cloud, const ObjectSpec& object,
                          const Eigen::Vector3d& viewpoint, const LocateParams& params) {
  LocateResult res;
  if (object.shapes.empty()) {
    res.message = "object '" + object.name + "' has no shapes";
    return res;
  }
  if (color_cloud.empty()) {
    res.message = "no points of colour " + object.color_hex;
    return res;
  }
  const double diameter = shapeDiameter(object.shapes);
  auto clusters =
      euclideanClusters(color_cloud, params.cluster_tolerance, params.min_cluster_points);
  std::vector<CloudRGB::Ptr> fitting;
  for (auto& c : clusters) {
    const double extent = clusterDiameter(*c);
    if (extent <= diameter + params.size_tolerance) fitting.push_back(c);
  }
  res.candidates = static_cast<int>(fitting.size());
  if (fitting.empty()) {
    res.message = std::to_string(clusters.size()) + " cluster(s) of colour " + object.color_hex +
                  ", none of the size of '" + object.name + "'";
    return res;
  }
  std::sort(fitting.begin(), fitting.end(),
            [](const CloudRGB::Ptr& a, const CloudRGB::Ptr& b) { return a->size() > b->size(); });
  // Parts of one object that the view sees apart (the tops of a stepped puzzle part seen
  // from above, the two cubes of a handle whose bar is hidden) are separate clusters:
  // clusters whose union still fits the shape's size are merged (greedily, biggest first).
  {
    std::vector<CloudRGB::Ptr> groups;
    std::vector<bool> used(fitting.size(), false);
    for (size_t i = 0; i < fitting.size(); ++i) {
      if (used[i]) continue;
      used[i] = true;
      CloudRGB::Ptr group(new CloudRGB(*fitting[i]));
      for (size_t j = i + 1; j < fitting.size(); ++j) {
        if (used[j]) continue;
        CloudRGB::Ptr merged(new CloudRGB(*group));
        *merged += *fitting[j];
        if (clusterDiameter(*merged) <= diameter + params.size_tolerance) {
          group = merged;
          used[j] = true;
        }
      }
      groups.push_back(group);
    }
    fitting.swap(groups);
    std::sort(fitting.begin(), fitting.end(),
              [](const CloudRGB::Ptr& a, const CloudRGB::Ptr& b) { return a->size() > b->size(); });
  }
  if (fitting.size() > 4) fitting.resize(4);
  StageTimer timer;
  CloudN::Ptr model = modelCloud(object.shapes, params.model_spacing);
  CloudN::Ptr coarse = modelCloud(object.shapes, params.feature_spacing);
  CloudN::Ptr icp_model = modelCloud(object.shapes, params.icp_model_spacing);
  timer.lap("models");
  const RestDirections rest = restDirections(object.shapes);
  std::vector<LocateResult> results;
  for (const auto& c : fitting)
    results.push_back(alignModel(*coarse, *model, *icp_model, *c, viewpoint, params, &rest));
  size_t best = 0;
  auto value = [](const LocateResult& r) { return r.inlier_ratio + 0.25 * r.fitness; };
  for (size_t i = 1; i < results.size(); ++i)
    if (value(results[i]) > value(results[best])) best = i;
  LocateResult out = results[best];
  out.candidates = res.candidates;
  {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& p : *fitting[best]) sum += Eigen::Vector3d(p.x, p.y, p.z);
    out.cluster_centre = sum / static_cast<double>(std::max<size_t>(1, fitting[best]->size()));
  }
  if (out.status == LocateResult::FOUND) {
    for (size_t i = 0; i < results.size(); ++i) {
      if (i == best || results[i].status != LocateResult::FOUND) continue;
      const double dist = (results[i].pose.translation() - out.pose.translation()).norm();
      if (value(results[i]) >= value(out) - params.ambiguity_margin &&
          dist > params.ambiguity_distance) {
        out.status = LocateResult::AMBIGUOUS;
        out.message = std::to_string(results.size()) + " clusters fit about as well";
      }
    }
  }
  return out;
}

}  // namespace euroc_vision
