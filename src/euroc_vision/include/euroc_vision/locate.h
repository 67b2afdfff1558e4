// Locating one object of the description in a colour cloud: Euclidean clusters of its
// colour, a size check against its shapes, FPFH + SampleConsensusPrerejective for the coarse
// pose (plus upright seeds), point-to-point ICP to refine, and a status that never
// invents a pose.
#pragma once

#include <string>
#include <vector>

#include "euroc_vision/description.h"
#include "euroc_vision/shapes.h"
#include "euroc_vision/types.h"

namespace euroc_vision {

struct LocateParams {
  double leaf = 0.003;               // cloud and model spacing, m
  double cluster_tolerance = 0.008;  // Euclidean clustering distance, m
  int min_cluster_points = 25;       // smaller clusters are noise
  double size_tolerance = 0.03;      // a cluster may exceed the shape's diameter by this
  double normal_radius = 0.012;      // m
  double feature_radius = 0.025;     // FPFH radius, m
  double feature_spacing = 0.005;    // spacing of the clouds the features are computed on
  double model_spacing = 0.002;      // spacing of the dense model (scores)
  // Spacing of the model the ICP aligns to (coarse and dense). Finer than the scene's
  // voxel lattice: a coarser model pulls a cube seen from above to the yaw at which its
  // lattice lines up with the world-aligned voxels.
  double icp_model_spacing = 0.001;
  // After the 3D ICP: a 2D ICP of the cluster onto the model's outline across the line of
  // sight (refineOutline; 0 iterations: off), kept if the 3D score drops by at most the margin.
  int outline_iterations = 30;
  // 0: the 2D ICP turns about the object origin; 1: it shifts across the line of sight too;
  // 2: it shifts while it searches (the pairs follow the outline), and the pose takes its
  // turn only, about the origin (the position stays the 3D fit's).
  int outline_shift = 2;
  // Only for a cluster with this share of its normals within acos(outline_face_cos) of the
  // line of sight (one face seen).
  double outline_face_cos = 0.94;
  double outline_face_share = 0.9;
  double outline_max_distance = 0.005;
  double outline_score_margin = 0.02;
  // The plane the object may rest on, in the cloud frame: normal (unit, upward; zero: none
  // known) . x + offset = 0, e.g. the table the same view saw (the node sets it). A pose
  // within rest_snap_angle of resting on it (a rest direction of the shape up: restDirections)
  // and whose lowest point lies within rest_contact_distance of it is set upright and refitted
  // with turns about the normal only (rest_iterations per stage), kept if the score drops by
  // at most rest_score_margin. The tilt is the noisy top face's to get wrong; the plane,
  // seen by the same camera, is not.
  Eigen::Vector3d support_normal = Eigen::Vector3d::Zero();
  double support_offset = 0.0;
  double rest_snap_angle = 0.09;
  double rest_contact_distance = 0.01;
  double rest_score_margin = 0.03;
  int rest_iterations = 20;
  // A rested pose gets the outline step (projected along the normal) whatever faces show.
  bool rest_outline = true;
  int ransac_iterations = 4000;
  int ransac_samples = 3;
  int ransac_randomness = 5;
  double ransac_similarity = 0.85;
  double max_correspondence = 0.01;  // prerejective inlier distance, m
  int icp_iterations = 40;
  // Whose point-to-point ICP refines the hypotheses: "own" (icpPointToPoint, batched FLANN
  // searches) or "pcl" (pcl::IterativeClosestPoint with the same distances, iterations and
  // stopping criteria; docs/benchmarks.md compares them).
  std::string icp_impl = "own";
  int max_icp_points = 400;  // scene points in the coarse (per hypothesis) ICP
  double icp_max_correspondence = 0.015;
  double inlier_threshold = 0.004;  // a scene point within this of the model supports it
  double min_inlier_ratio = 0.6;    // below: NOT_FOUND
  // A scene point whose normal is this curved (PCL's surface variation, 0..1/3) has no
  // normal to compare: for the found / not found decision it counts by distance alone.
  double unreliable_normal_curvature = 0.1;
  // The inlier distance of the found / not found decision (and of the inlier ratio, fitness
  // and rmse reported) when larger than inlier_threshold, which ranks the hypotheses: the
  // node sets it from the view's depth noise.
  double decision_threshold = 0.0;
  double min_fitness = 0.25;         // below (little of the visible side seen): AMBIGUOUS
  double ambiguity_margin = 0.05;    // a second candidate within this score: AMBIGUOUS
  double ambiguity_distance = 0.03;  // ... and at least this far from the best
  int yaw_seeds = 8;                 // upright seeds over a quarter... full turn
  bool box_yaw_seeds = true;         // yaw of the footprint's smallest rectangle, 4 turns
  bool axis_seeds = true;            // elongated shapes: long axis on the cluster's
  // A seed whose coarse fit reaches both (inlier ratio, fitness) skips the RANSAC stage.
  double seed_accept_inliers = 0.85;
  double seed_accept_fitness = 0.5;
  int max_dense_points = 1500;  // scene points in the dense ICP (all are scored)
  int seed_keep = 10;           // seeds (best scored as they are) that get the coarse ICP
  double dense_margin = 0.1;    // the runner-up is refined densely if within this score
  unsigned seed = 0;            // for the random sampling of the coarse alignment
};

struct LocateResult {
  enum Status { NOT_FOUND = 0, FOUND = 1, AMBIGUOUS = 2 };
  Status status = NOT_FOUND;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // object origin in the cloud frame
  double fitness = 0.0;  // fraction of front-facing model points matched by the scene
  // fraction of the cluster's points within max(inlier_threshold, decision_threshold) of the
  // model at the chosen pose, with a normal that agrees where the point's normal is reliable
  double inlier_ratio = 0.0;
  double rmse = 0.0;       // of the inliers, m
  size_t point_count = 0;  // points of the chosen cluster
  bool rested = false;     // the pose is set upright on LocateParams' support plane
  std::string rest_note;   // with a support plane and not rested: why not
  int candidates = 0;      // clusters that passed the size check
  // Centroid (cloud frame) of the cluster the result comes from, whatever the status: where
  // to look closer when the fit failed (valid when candidates > 0).
  Eigen::Vector3d cluster_centre = Eigen::Vector3d::Zero();
  std::string message;
};

// The node's defaults for one sensor pair (`tcp`: the close-range TCP cameras, else the
// scene cameras); ~<sensor>/... parameters override them.
LocateParams defaultLocateParams(bool tcp);

// Clusters (Euclidean) of the cloud; each at least min_points.
std::vector<CloudRGB::Ptr> euclideanClusters(const CloudRGB& cloud, double tolerance,
                                             int min_points);

// Largest distance between two points of the cluster (two farthest-point sweeps: a lower
// bound within a few percent; independent of the cluster's orientation).
double clusterDiameter(const CloudRGB& cluster);

// Coarse + fine registration of a model (object frame; `coarse` sampled at
// feature_spacing for the features, `model` at model_spacing for scoring, `icp_model` at
// icp_model_spacing for the ICP) to a cluster (world) seen from `viewpoint`. Returns the
// object pose, and its scores in the result.
// `rest`: the shape's rest directions (the support plane step; none: skipped).
LocateResult alignModel(const CloudN& coarse, const CloudN& model, const CloudN& icp_model,
                        const CloudRGB& cluster, const Eigen::Vector3d& viewpoint,
                        const LocateParams& params, const RestDirections* rest = nullptr);

// The ICP refinement alone (as the dense stage runs it; params.icp_impl chooses whose, with
// params.icp_iterations per distance): `scene` (world) onto `model` (object frame) from the
// object pose `start`, once per correspondence distance in turn. Returns the refined pose.
Eigen::Isometry3d refineByIcp(const CloudN& scene, const CloudN& model,
                              const Eigen::Isometry3d& start, const LocateParams& params,
                              const std::vector<double>& distances);

// The whole pipeline on a cloud that holds the object's colour.
LocateResult locateObject(const CloudRGB& color_cloud, const ObjectSpec& object,
                          const Eigen::Vector3d& viewpoint, const LocateParams& params);

}  // namespace euroc_vision
