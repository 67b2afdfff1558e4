#include "euroc_vision/locate.h"

#include <pcl/common/centroid.h>
#include <pcl/common/common.h>
#include <pcl/common/transforms.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/registration/icp.h>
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
// (the ICP's searches dominate a close look's time).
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

// The target of PCL's IterativeClosestPoint (icp_impl "pcl"): the model's points and their
// kd-tree, built once per model as NearestIndex is (the ICP is told not to rebuild it).
struct PclTarget {
  explicit PclTarget(const CloudN& model)
      : cloud(new pcl::PointCloud<pcl::PointXYZ>), tree(new pcl::search::KdTree<pcl::PointXYZ>) {
    cloud->reserve(model.size());
    for (const auto& p : model) cloud->emplace_back(p.x, p.y, p.z);
    if (!cloud->empty()) tree->setInputCloud(cloud);
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree;
};

// icpPointToPoint by pcl::IterativeClosestPoint<PointXYZ, PointXYZ> (its SVD estimation, no
// reciprocal pairs). The criteria mapped onto PCL's: max_distance the correspondence
// distance, `iterations` the maximum; a step's translation squared <= 1e-9 m^2
// (TransformationEpsilon) with the cosine of its angle >= 1 - 1e-7
// (TransformationRotationEpsilon); the relative change of the pairs' MSE 1e-5
// (EuclideanFitnessEpsilon); PCL's absolute MSE 1e-12 and its 3 pairs at least are ours.
// False when PCL found too few pairs at the start (no motion).
bool icpPcl(const CloudN& scene, const PclTarget& target, double max_distance, int iterations,
            Eigen::Isometry3d* out) {
  if (scene.size() < 3 || target.cloud->empty() || iterations < 1) return false;
  pcl::PointCloud<pcl::PointXYZ>::Ptr src(new pcl::PointCloud<pcl::PointXYZ>);
  src->reserve(scene.size());
  for (const auto& p : scene) src->emplace_back(p.x, p.y, p.z);
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setSearchMethodTarget(target.tree, true);
  icp.setInputSource(src);
  icp.setInputTarget(target.cloud);
  icp.setMaxCorrespondenceDistance(max_distance);
  icp.setMaximumIterations(iterations);
  icp.setTransformationEpsilon(1e-9);
  icp.setTransformationRotationEpsilon(1.0 - 1e-7);
  icp.setEuclideanFitnessEpsilon(1e-5);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  icp.align(aligned);
  const Eigen::Matrix4d M = icp.getFinalTransformation().cast<double>();
  if (!M.allFinite() || (!icp.hasConverged() && M.isIdentity())) return false;
  *out = Eigen::Isometry3d(M);
  return true;
}

// ICP of the scene (moved into the object frame by the hypothesis) onto the model; returns
// the refined object pose in the world. `model_index`: the model's nearest-point index,
// built once per model (not once per ICP run); `pcl_target`: the same model for PCL's ICP
// (used when params.icp_impl is "pcl").
Eigen::Isometry3d refine(const CloudN::Ptr& scene, const CloudN::Ptr& model,
                         const NearestIndex& model_index, const Eigen::Isometry3d& T_world_obj,
                         const LocateParams& params, const std::vector<double>& distances,
                         const PclTarget* pcl_target = nullptr) {
  const bool use_pcl = pcl_target != nullptr && params.icp_impl == "pcl";
  Eigen::Isometry3d T = T_world_obj;
  for (double dist : distances) {
    CloudN moved;
    pcl::transformPointCloudWithNormals(*scene, moved, T.inverse().matrix().cast<float>());
    Eigen::Isometry3d D;
    const bool ok =
        use_pcl ? icpPcl(moved, *pcl_target, dist, params.icp_iterations, &D)
                : icpPointToPoint(moved, *model, model_index, dist, params.icp_iterations, &D);
    if (!ok) continue;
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
  // The close looks' ICP against a 1 mm model, finer than their 3 mm voxels (a coarser one
  // locks a cube's yaw to the voxel lattice), 20 iterations; the scene views' against 2 mm.
  l.icp_model_spacing = tcp ? 0.001 : 0.002;
  l.icp_iterations = tcp ? 20 : 40;
  // The scene views' clouds (5 mm leaf, their error ~1 cm from the calibration) need fewer
  // dense points and seeds than the close looks: more cost time and gain no accuracy.
  l.max_dense_points = tcp ? 1500 : 600;
  l.seed_keep = tcp ? 10 : 5;
  // The scene views' outline along the table's normal blurs with their depth noise along the
  // oblique rays: their rested poses skip it.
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

namespace {

// Points of a plane as a cloud (z = 0), for a NearestIndex.
CloudN planeCloud(const std::vector<Eigen::Vector2d>& pts) {
  CloudN out;
  out.resize(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    out[i].x = static_cast<float>(pts[i].x());
    out[i].y = static_cast<float>(pts[i].y());
    out[i].z = 0.0f;
  }
  return out;
}

// The pairs of refineOutline's 2D ICP: the model's sensor-facing side projected into the
// object plane (a), the cluster projected into the world plane (b), each point paired with
// its nearest neighbour on the other side within max_distance.
class OutlinePairs {
 public:
  OutlinePairs(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
               double max_distance)
      : a_(a),
        b_(b),
        ta_(planeCloud(a)),
        tb_(planeCloud(b)),
        md2_(static_cast<float>(max_distance * max_distance)),
        qa_(3 * a.size(), 0.0f),
        qb_(3 * b.size(), 0.0f) {}

  // The pairs (object, world) with the object plane mapped by q -> R2 q + t2.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> at(const Eigen::Matrix2d& R2,
                                                              const Eigen::Vector2d& t2) {
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
    for (size_t i = 0; i < a_.size(); ++i) {
      const Eigen::Vector2d w = R2 * a_[i] + t2;
      qa_[3 * i] = static_cast<float>(w.x()), qa_[3 * i + 1] = static_cast<float>(w.y());
    }
    tb_.nearest(qa_.data(), a_.size(), &idx_, &d2_);
    for (size_t i = 0; i < a_.size(); ++i)
      if (idx_[i] >= 0 && d2_[i] <= md2_) pairs.emplace_back(a_[i], b_[idx_[i]]);
    for (size_t i = 0; i < b_.size(); ++i) {
      const Eigen::Vector2d o = R2.transpose() * (b_[i] - t2);
      qb_[3 * i] = static_cast<float>(o.x()), qb_[3 * i + 1] = static_cast<float>(o.y());
    }
    ta_.nearest(qb_.data(), b_.size(), &idx_, &d2_);
    for (size_t i = 0; i < b_.size(); ++i)
      if (idx_[i] >= 0 && d2_[i] <= md2_) pairs.emplace_back(a_[idx_[i]], b_[i]);
    return pairs;
  }

 private:
  const std::vector<Eigen::Vector2d>& a_;
  const std::vector<Eigen::Vector2d>& b_;
  const NearestIndex ta_, tb_;
  const float md2_;
  std::vector<float> qa_, qb_;
  std::vector<int> idx_;
  std::vector<float> d2_;
};

// The turn (2D Procrustes) that best maps the pairs' first points onto their second, about
// their centroids with `shift`, else about the object origin (which t2 maps); returns its
// angle, sets R2 to it and *t_next to the shift that goes with it (t2 without `shift`).
double bestTurn(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& pairs, bool shift,
                const Eigen::Vector2d& t2, Eigen::Matrix2d* R2, Eigen::Vector2d* t_next) {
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
  *R2 << std::cos(next), -std::sin(next), std::sin(next), std::cos(next);
  *t_next = shift ? Eigen::Vector2d(mb - *R2 * ma) : t2;
  return next;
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
  OutlinePairs outline(a2, b2, max_distance);
  // object plane -> world plane: q -> R2 q + t2
  Eigen::Matrix2d R2;
  R2 << (R0 * f1).dot(e1), (R0 * f2).dot(e1), (R0 * f1).dot(e2), (R0 * f2).dot(e2);
  const Eigen::Vector3d o0 = T0.translation() - c;
  Eigen::Vector2d t2(o0.dot(e1), o0.dot(e2));
  const double angle0 = std::atan2(R2(1, 0), R2(0, 0));
  const Eigen::Vector2d t0 = t2;
  double angle = angle0;
  for (int it = 0; it < iterations; ++it) {
    const auto pairs = outline.at(R2, t2);
    if (pairs.size() < 10) return T0;
    Eigen::Vector2d t_next;
    const double next = bestTurn(pairs, shift_mode != 0, t2, &R2, &t_next);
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

// The cluster with normals on a voxel grid of `spacing` (the features' sparser copy), its
// normals unit again after the grid's averaging.
CloudN::Ptr sparseCopy(const CloudN::Ptr& scene, double spacing) {
  CloudN::Ptr sparse(new CloudN);
  pcl::VoxelGrid<PointN> grid;
  grid.setInputCloud(scene);
  const float s = static_cast<float>(spacing);
  grid.setLeafSize(s, s, s);
  grid.filter(*sparse);
  for (auto& p : *sparse) {
    const Eigen::Vector3f n(p.normal_x, p.normal_y, p.normal_z);
    const float len = n.norm();
    if (len > 0) p.normal_x /= len, p.normal_y /= len, p.normal_z /= len;
  }
  return sparse;
}

// Every k-th point of the cloud, k the smallest step that leaves at most max_points.
CloudN::Ptr everyKth(const CloudN& cloud, int max_points) {
  CloudN::Ptr thin(new CloudN);
  const size_t step =
      std::max<size_t>(1, (cloud.size() + max_points - 1) / std::max(1, max_points));
  for (size_t i = 0; i < cloud.size(); i += step) thin->push_back(cloud[i]);
  return thin;
}

// max_points of the cloud evenly spread over its indices (the cloud itself when it has no
// more, or max_points <= 0).
CloudN::Ptr evenSubset(const CloudN::Ptr& cloud, int max_points) {
  if (max_points <= 0 || static_cast<int>(cloud->size()) <= max_points) return cloud;
  CloudN::Ptr out(new CloudN);
  const double step = static_cast<double>(cloud->size()) / max_points;
  for (double i = 0; i < cloud->size(); i += step) out->push_back((*cloud)[static_cast<size_t>(i)]);
  return out;
}

// The seed turned by R and placed so that the centroid of the model's part that faces the
// sensor (normals within kSeedFacing of the line of sight) lies on the cluster's centroid;
// false when no model point faces the sensor.
bool placeSeed(const CloudN& coarse, const Eigen::Matrix3d& R, const Eigen::Vector3d& centroid,
               const Eigen::Vector3d& view_dir, Eigen::Isometry3d* out) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  Eigen::Vector3d front = Eigen::Vector3d::Zero();
  size_t n = 0;
  for (const auto& m : coarse) {
    const Eigen::Vector3d nrm = T.linear() * Eigen::Vector3d(m.normal_x, m.normal_y, m.normal_z);
    if (nrm.dot(-view_dir) < kSeedFacing) continue;
    front += T.linear() * Eigen::Vector3d(m.x, m.y, m.z);
    ++n;
  }
  if (n == 0) return false;
  T.translation() = centroid - front / static_cast<double>(n);
  *out = T;
  return true;
}

// The yaw in [0, 90) deg (whole degrees) at which the footprint of the points has the
// smallest axis-aligned rectangle (a box's edges, a handle's bar).
double footprintYaw(const CloudN& points) {
  double best_area = 1e18, best_yaw = 0.0;
  for (int k = 0; k < 90; ++k) {
    const double a = k * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (const auto& p : points) {
      const double x = c * p.x + s * p.y, y = -s * p.x + c * p.y;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
    if ((x1 - x0) * (y1 - y0) < best_area) best_area = (x1 - x0) * (y1 - y0), best_yaw = a;
  }
  return best_yaw;
}

// Whether the cluster shows one face: outline_face_share of its normals within
// acos(outline_face_cos) of the line of sight.
bool oneFaceSeen(const CloudN& scene, const Eigen::Vector3d& viewpoint,
                 const LocateParams& params) {
  size_t facing = 0;
  for (const auto& p : scene) {
    const Eigen::Vector3d to_view = (viewpoint - Eigen::Vector3d(p.x, p.y, p.z)).normalized();
    if (Eigen::Vector3d(p.normal_x, p.normal_y, p.normal_z).dot(to_view) >= params.outline_face_cos)
      ++facing;
  }
  return facing >= params.outline_face_share * static_cast<double>(scene.size());
}

using Candidate = std::pair<Score, Eigen::Isometry3d>;

// alignModel's pipeline on one cluster (with normals), step by step: seeds, their coarse
// ICP, a RANSAC hypothesis when no seed fits, the dense ICP of the best, the support plane
// and outline refinements, the found / not found decision.
class Aligner {
 public:
  Aligner(const CloudN& coarse, const CloudN& model, const CloudN& icp_model,
          const CloudN::Ptr& scene, const Eigen::Vector3d& viewpoint, const LocateParams& params,
          StageTimer* timer)
      : params_(params),
        viewpoint_(viewpoint),
        timer_(*timer),
        model_(new CloudN(model)),
        coarse_(new CloudN(coarse)),
        icp_model_(new CloudN(icp_model)),
        scene_(scene),
        // Features on a sparser copy of the scene (as sparse as the coarse model).
        sparse_(sparseCopy(scene, params.feature_spacing)),
        model_index_(*model_),
        coarse_index_(*coarse_),
        icp_index_(*icp_model_),
        pcl_target_(params.icp_impl == "pcl" ? new PclTarget(*icp_model_) : nullptr),
        coarse_threshold_(std::max(params.inlier_threshold, params.feature_spacing)) {}

  // Seeds: upright, turned about z, placed on the cluster (placeSeed); at the yaw of the
  // cluster's footprint in four quarter turns (box_yaw_seeds: a box seen from above is pinned
  // in yaw by a few side points only, and ICP from 22.5 degrees off stops short); and for
  // elongated shapes, the model's long axis on the cluster's (axisSeeds).
  std::vector<Eigen::Isometry3d> seeds() {
    Eigen::Vector4f c4;
    pcl::compute3DCentroid(*scene_, c4);
    const Eigen::Vector3d centroid = c4.head<3>().cast<double>();
    const Eigen::Vector3d view_dir = (centroid - viewpoint_).normalized();
    std::vector<Eigen::Isometry3d> out;
    const auto upright = [&](double yaw) {
      Eigen::Isometry3d T;
      const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      if (placeSeed(*coarse_, R, centroid, view_dir, &T)) out.push_back(T);
    };
    const int yaws = std::max(0, params_.yaw_seeds);
    for (int k = 0; k < yaws; ++k) upright(2 * M_PI * k / yaws);
    if (params_.box_yaw_seeds) {
      const double yaw = footprintYaw(*sparse_);
      for (int k = 0; k < 4; ++k) upright(yaw + k * M_PI / 2);
    }
    if (params_.axis_seeds)
      for (const auto& T : axisSeeds(*coarse_, *sparse_, viewpoint_)) out.push_back(T);
    timer_.lap("seeds");
    return out;
  }

  // The coarse ICP of the hypotheses, on at most max_icp_points of the sparse scene with half
  // the iterations: it only has to bring a hypothesis into the basin of the dense stage. Of
  // more than seed_keep hypotheses, only the most promising (scored as they are) go through.
  void coarseRefine(std::vector<Eigen::Isometry3d> hypotheses) {
    thin_ = everyKth(*sparse_, params_.max_icp_points);
    coarse_params_ = params_;
    coarse_params_.icp_iterations = std::max(5, params_.icp_iterations / 2);
    if (params_.seed_keep > 0 && static_cast<int>(hypotheses.size()) > params_.seed_keep) {
      hypotheses = mostPromising(hypotheses);
      timer_.lap("seed prescore");
    }
    for (const auto& h : hypotheses) coarseFit(h);
    timer_.lap("seed icp");
  }

  // Whether a score needs no RANSAC hypothesis (the seeds fit well).
  bool good(const Score& sc) const {
    return sc.explained >= params_.seed_accept_inliers && sc.fitness >= params_.seed_accept_fitness;
  }

  bool goodCoarse() const {
    Score b;
    for (const auto& r : ranked_)
      if (r.first.value > b.value) b = r.first;
    return good(b);
  }

  // FPFH + prerejective RANSAC (model -> scene): one more hypothesis, coarse-fitted. False
  // when RANSAC does not converge.
  bool ransac() {
    ransac_done_ = true;
    Features::Ptr fm = cachedModelFeatures(coarse_, params_.feature_radius);
    Features::Ptr fs = fpfh(sparse_, params_.feature_radius);
    pcl::SampleConsensusPrerejective<PointN, PointN, pcl::FPFHSignature33> sac;
    sac.setInputSource(coarse_);
    sac.setSourceFeatures(fm);
    sac.setInputTarget(sparse_);
    sac.setTargetFeatures(fs);
    sac.setMaximumIterations(params_.ransac_iterations);
    sac.setNumberOfSamples(params_.ransac_samples);
    sac.setCorrespondenceRandomness(params_.ransac_randomness);
    sac.setSimilarityThreshold(static_cast<float>(params_.ransac_similarity));
    sac.setMaxCorrespondenceDistance(params_.max_correspondence);
    sac.setInlierFraction(0.15f);
    std::srand(params_.seed);
    CloudN aligned;
    sac.align(aligned);
    const bool ok = sac.hasConverged();
    if (ok) coarseFit(Eigen::Isometry3d(sac.getFinalTransformation().cast<double>()));
    timer_.lap("ransac");
    return ok;
  }

  // The dense ICP on at most max_dense_points of the scene (all of them are scored) of the
  // best coarse candidates; a seed that looked good coarsely but not densely gets RANSAC's
  // hypothesis after all.
  void denseRefine() {
    dense_ = evenSubset(scene_, params_.max_dense_points);
    denseStage(ranked_);
    if (!good(best_) && !ransac_done_) {
      const size_t before = ranked_.size();
      if (ransac()) denseStage({ranked_.begin() + before, ranked_.end()});
    }
    timer_.lap("dense icp");
  }

  // Upright on the support plane (restOnSupport), kept if the score holds; true if kept.
  bool rest(const RestDirections* rest, std::string* note) {
    if (rest == nullptr || !(params_.support_normal.norm() > 0.5) || !(best_.value >= 0.0))
      return false;
    bool rested = false;
    Eigen::Isometry3d T;
    if (restOnSupport(*dense_, *icp_model_, icp_index_, *rest, best_T_, params_, &T, note)) {
      const Score sc = rankAt(T);
      if (sc.value >= best_.value - params_.rest_score_margin) {
        best_ = sc;
        best_T_ = T;
        rested = true;
      } else {
        *note = "upright the score drops " + std::to_string(best_.value - sc.value);
      }
    }
    timer_.lap("rest");
    return rested;
  }

  // The outline across the line of sight (refineOutline; along the plane's normal when
  // rested), kept if the 3D score holds. Only where one face is seen (or rested with
  // rest_outline): where side faces show, the 3D ICP has them to pin the turn, and the
  // outline, lopsided by them, does worse.
  void outline(bool rested) {
    if (params_.outline_iterations <= 0 || !(best_.value >= 0.0) ||
        !((rested && params_.rest_outline) || oneFaceSeen(*scene_, viewpoint_, params_)))
      return;
    const Eigen::Isometry3d T =
        refineOutline(*scene_, *model_, best_T_, viewpoint_, params_.outline_max_distance,
                      params_.outline_iterations, params_.outline_shift,
                      rested ? Eigen::Vector3d(-params_.support_normal) : Eigen::Vector3d::Zero());
    const Score sc = rankAt(T);
    if (sc.value >= best_.value - params_.outline_score_margin) {
      best_ = sc;
      best_T_ = T;
    }
    timer_.lap("outline");
  }

  // The decision on the chosen pose: at the view's own noise (decision_threshold), with the
  // points whose normals cannot tell counted by distance. The ranking keeps the tight
  // inlier_threshold and the normals: a wide band ranks tilted fits of a noisy face alike.
  void decide(bool rested, LocateResult* res) const {
    res->pose = best_T_;
    res->rested = rested;
    Score decision = best_;
    if (best_.value >= 0.0) {
      CloudN obj;
      pcl::transformPointCloudWithNormals(*scene_, obj, best_T_.inverse().matrix().cast<float>());
      decision = score(obj, model_, model_index_, best_T_.inverse() * viewpoint_,
                       std::max(params_.inlier_threshold, params_.decision_threshold),
                       params_.unreliable_normal_curvature);
    }
    res->inlier_ratio = decision.explained;
    res->fitness = decision.fitness;
    res->rmse = decision.rmse;
    if (best_.value < 0.0 || decision.explained < params_.min_inlier_ratio) {
      res->status = LocateResult::NOT_FOUND;
      res->message = "best fit explains only " + std::to_string(decision.explained) +
                     " of the cluster's points (fitness " + std::to_string(decision.fitness) + ")";
    } else if (decision.fitness < params_.min_fitness) {
      // The cluster lies on the model, but the model's visible side is mostly unseen: the
      // pose is not pinned down (a part seen alone fits in several places).
      res->status = LocateResult::AMBIGUOUS;
      res->message = "fitness " + std::to_string(decision.fitness) + " < " +
                     std::to_string(params_.min_fitness) + ": too little of the object seen";
    } else {
      res->status = LocateResult::FOUND;
    }
  }

 private:
  // The seed_keep hypotheses that score best as they are (a loose threshold, the thinned
  // scene).
  std::vector<Eigen::Isometry3d> mostPromising(const std::vector<Eigen::Isometry3d>& hypotheses) {
    std::vector<std::pair<double, size_t>> pre;
    for (size_t i = 0; i < hypotheses.size(); ++i) {
      CloudN obj;
      pcl::transformPointCloudWithNormals(*thin_, obj,
                                          hypotheses[i].inverse().matrix().cast<float>());
      pre.emplace_back(score(obj, coarse_, coarse_index_, hypotheses[i].inverse() * viewpoint_,
                             params_.icp_max_correspondence)
                           .value,
                       i);
    }
    std::sort(pre.begin(), pre.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<Eigen::Isometry3d> kept;
    for (int i = 0; i < params_.seed_keep; ++i) kept.push_back(hypotheses[pre[i].second]);
    return kept;
  }

  // The coarse ICP of one hypothesis, ranked against the coarse model.
  void coarseFit(const Eigen::Isometry3d& h) {
    const Eigen::Isometry3d T = refine(thin_, icp_model_, icp_index_, h, coarse_params_,
                                       {params_.icp_max_correspondence}, pcl_target_.get());
    CloudN obj;
    pcl::transformPointCloudWithNormals(*sparse_, obj, T.inverse().matrix().cast<float>());
    ranked_.emplace_back(
        score(obj, coarse_, coarse_index_, T.inverse() * viewpoint_, coarse_threshold_,
              params_.unreliable_normal_curvature, params_.decision_threshold),
        T);
  }

  // The ranking score of a pose: the whole cluster against the dense model.
  Score rankAt(const Eigen::Isometry3d& T) const {
    CloudN obj;
    pcl::transformPointCloudWithNormals(*scene_, obj, T.inverse().matrix().cast<float>());
    return score(obj, model_, model_index_, T.inverse() * viewpoint_, params_.inlier_threshold,
                 params_.unreliable_normal_curvature, params_.decision_threshold);
  }

  // The dense ICP of the best candidate, and of the runner-up only when it scored about as
  // well; the best of them becomes best_ if it beats it.
  void denseStage(std::vector<Candidate> cands) {
    std::sort(cands.begin(), cands.end(),
              [](const auto& a, const auto& b) { return a.first.value > b.first.value; });
    if (cands.size() > 1 && cands[1].first.value < cands[0].first.value - params_.dense_margin)
      cands.resize(1);
    if (cands.size() > 2) cands.resize(2);
    for (const auto& h : cands) {
      const Eigen::Isometry3d T =
          refine(dense_, icp_model_, icp_index_, h.second, params_,
                 {params_.icp_max_correspondence / 2, params_.icp_max_correspondence / 4},
                 pcl_target_.get());
      const Score sc = rankAt(T);
      if (sc.value > best_.value) {
        best_ = sc;
        best_T_ = T;
      }
    }
  }

  const LocateParams& params_;
  const Eigen::Vector3d viewpoint_;
  StageTimer& timer_;
  const CloudN::Ptr model_, coarse_, icp_model_, scene_, sparse_;
  const NearestIndex model_index_, coarse_index_, icp_index_;
  const std::unique_ptr<PclTarget> pcl_target_;  // icp_impl "pcl" only
  const double coarse_threshold_;
  LocateParams coarse_params_;     // the coarse ICP's (fewer iterations)
  CloudN::Ptr thin_, dense_;       // the scene of the coarse ICP, of the dense ICP
  std::vector<Candidate> ranked_;  // the coarse candidates
  bool ransac_done_ = false;
  Score best_;  // the best dense candidate so far, at best_T_
  Eigen::Isometry3d best_T_ = Eigen::Isometry3d::Identity();
};

// The clusters of the colour cloud no larger than the object (its diameter + size_tolerance),
// biggest first; `count`: how many clusters there were.
std::vector<CloudRGB::Ptr> clustersOfTheSize(const CloudRGB& cloud, double diameter,
                                             const LocateParams& params, size_t* count) {
  const auto clusters =
      euclideanClusters(cloud, params.cluster_tolerance, params.min_cluster_points);
  *count = clusters.size();
  std::vector<CloudRGB::Ptr> fitting;
  for (auto& c : clusters) {
    const double extent = clusterDiameter(*c);
    if (extent <= diameter + params.size_tolerance) fitting.push_back(c);
  }
  std::sort(fitting.begin(), fitting.end(),
            [](const CloudRGB::Ptr& a, const CloudRGB::Ptr& b) { return a->size() > b->size(); });
  return fitting;
}

// Parts of one object that the view sees apart (the tops of a stepped puzzle part seen from
// above, the two cubes of a handle whose bar is hidden) are separate clusters: clusters
// (biggest first) whose union still fits within max_diameter are merged, greedily; the
// groups biggest first.
std::vector<CloudRGB::Ptr> mergeParts(const std::vector<CloudRGB::Ptr>& fitting,
                                      double max_diameter) {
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
      if (clusterDiameter(*merged) <= max_diameter) {
        group = merged;
        used[j] = true;
      }
    }
    groups.push_back(group);
  }
  std::sort(groups.begin(), groups.end(),
            [](const CloudRGB::Ptr& a, const CloudRGB::Ptr& b) { return a->size() > b->size(); });
  return groups;
}

double resultValue(const LocateResult& r) { return r.inlier_ratio + 0.25 * r.fitness; }

// A FOUND best is AMBIGUOUS when another cluster's FOUND fit scores about as well
// (ambiguity_margin) at least ambiguity_distance away.
void checkAmbiguity(const std::vector<LocateResult>& results, size_t best,
                    const LocateParams& params, LocateResult* out) {
  if (out->status != LocateResult::FOUND) return;
  for (size_t i = 0; i < results.size(); ++i) {
    if (i == best || results[i].status != LocateResult::FOUND) continue;
    const double dist = (results[i].pose.translation() - out->pose.translation()).norm();
    if (resultValue(results[i]) >= resultValue(*out) - params.ambiguity_margin &&
        dist > params.ambiguity_distance) {
      out->status = LocateResult::AMBIGUOUS;
      out->message = std::to_string(results.size()) + " clusters fit about as well";
    }
  }
}

}  // namespace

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
  CloudN::Ptr scene = withNormals(cluster, viewpoint, params.normal_radius);
  timer.lap("normals");
  if (scene->size() < 3) {
    res.message = "no normals on the cluster";
    return res;
  }
  Aligner align(coarse_in, model_in, icp_in, scene, viewpoint, params, &timer);
  align.coarseRefine(align.seeds());
  // Coarse-to-fine: RANSAC only when no seed fits well (coarse here, dense below).
  if (!align.goodCoarse()) align.ransac();
  align.denseRefine();
  const bool rested = align.rest(rest, &res.rest_note);
  align.outline(rested);
  align.decide(rested, &res);
  return res;
}

Eigen::Isometry3d refineByIcp(const CloudN& scene, const CloudN& model,
                              const Eigen::Isometry3d& start, const LocateParams& params,
                              const std::vector<double>& distances) {
  const CloudN::Ptr s(new CloudN(scene)), m(new CloudN(model));
  const NearestIndex index(*m);
  const std::unique_ptr<PclTarget> target(params.icp_impl == "pcl" ? new PclTarget(*m) : nullptr);
  return refine(s, m, index, start, params, distances, target.get());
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
  size_t clusters = 0;
  std::vector<CloudRGB::Ptr> fitting = clustersOfTheSize(color_cloud, diameter, params, &clusters);
  res.candidates = static_cast<int>(fitting.size());
  if (fitting.empty()) {
    res.message = std::to_string(clusters) + " cluster(s) of colour " + object.color_hex +
                  ", none of the size of '" + object.name + "'";
    return res;
  }
  fitting = mergeParts(fitting, diameter + params.size_tolerance);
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
  for (size_t i = 1; i < results.size(); ++i)
    if (resultValue(results[i]) > resultValue(results[best])) best = i;
  LocateResult out = results[best];
  out.candidates = res.candidates;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : *fitting[best]) sum += Eigen::Vector3d(p.x, p.y, p.z);
  out.cluster_centre = sum / static_cast<double>(std::max<size_t>(1, fitting[best]->size()));
  checkAmbiguity(results, best, params, &out);
  return out;
}

}  // namespace euroc_vision
