// One captured view of a camera pair, without ROS: the depth frames and the colour image to
// a corrected, filtered cloud, the rays for the obstacle map and the object cloud's points;
// then the map and the sensor's object cloud updated with it.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "euroc_vision/cloud.h"
#include "euroc_vision/filters.h"
#include "euroc_vision/locate.h"
#include "euroc_vision/occupancy_map.h"

namespace euroc_vision {

// Per-sensor settings ("scene", "tcp"): the node's ~scene/... and ~tcp/..., defaults in
// config/vision.yaml (the members' zeros are never used).
struct SensorConfig {
  std::string rgb_camera, depth_camera;
  int frames = 0;
  double leaf = 0.0;
  double table_height = 0.0;
  double min_range = 0.0;
  double max_range = 0.0;
  double occlusion_tolerance = 0.0;
  double self_filter_margin = 0.0;
  // A point of the object cloud that a new view sees past (depth beyond it by more than
  // stale_tolerance all around within stale_margin) is dropped before the merge.
  double stale_tolerance = 0.0;
  double stale_margin = 0.0;
  // Correct each view's world frame by the table and the robot it sees (fitViewCorrection).
  bool correct_view = false;
  bool correct_with_robot = false;
  ViewCorrectionParams correction;  // robot_band, max_translation, max_rotation from the file
  // The TCP cameras: estimate their mount error from two views of one object with the TCP
  // turned against each other (estimateMountOffset) and take it out of later views.
  bool mount_offset = false;
  double mount_offset_max = 0.0;       // m: a longer offset is refused
  double mount_offset_min_turn = 0.0;  // sqrt(2 eigenvalue) (pi turn: 2; tilt t: 2 sin(t/2))
  double mount_offset_moved = 0.0;     // m beyond 2 mount_offset_max: the object moved
  // locate's decision_threshold: this many times the views' depth noise (planeNoise)
  double inlier_noise_factor = 0.0;
  // m: a view whose table points scatter more than this about their plane is refused
  // (tooNoisy): heavy noise would put cells into free space and skew every fit
  double max_table_noise = 0.0;
  // Estimates near resting on the table plane of the view are set upright on it
  // (LocateParams::support_normal).
  bool rest_on_table = false;
  LocateParams locate;  // defaultLocateParams, its parameters from the file
};

// The node's settings of every view, whatever its sensor.
struct ViewSettings {
  double held_margin = 0.0;         // m: the held object's primitives grown by this
  double held_colour_margin = 0.0;  // < 0: the held object's colour is not filtered
  double robot_clear_margin = 0.0;  // m: the robot's primitives cleared in the map grown by this
  int free_ray_stride = 0;          // of the pixels without a return (missingRayEnds)
};

// A captured view and what is known at its stamp (world frame).
struct ViewInput {
  std::vector<DepthImage> depth;  // consecutive frames of the still depth camera
  RgbImage rgb;
  Intrinsics k_depth, k_rgb;
  Eigen::Isometry3d T_world_depth = Eigen::Isometry3d::Identity();  // believed
  Eigen::Isometry3d T_rgb_depth = Eigen::Isometry3d::Identity();
  std::vector<Primitive> robot, held;  // the robot's links, the object it holds
  // The held object's colour near the TCP is dropped too (held_colour set): the camera sees
  // the object where it really is in the fingers, which its model misses.
  bool held_colour = false;
  ColorClass held_class;
  Eigen::Vector3d tcp = Eigen::Vector3d::Zero();
  double table_size_x = 0.0, table_size_y = 0.0;
  std::map<std::string, ColorClass> classes;  // the description's colours
  // The sensor's latest accepted correction; the fit starts from it unless refit_correction
  // (then from the believed pose) and keeps it when refused.
  Eigen::Isometry3d prior = Eigen::Isometry3d::Identity();
  bool refit_correction = false;
  Eigen::AlignedBox3d map_bounds;  // the obstacle map's
  double map_resolution = 0.0;
};

struct ProcessedView {
  DepthImage depth;  // the frames' average
  Intrinsics k_depth;
  CloudRGB::Ptr cloud;  // every point with a return in range (corrected)
  Eigen::Isometry3d T_world_depth = Eigen::Isometry3d::Identity();  // corrected
  bool corrected = false;  // a correction was fitted and accepted
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();  // applied: accepted or prior
  std::string correction_note;     // the correction's numbers for the log; "off"
  size_t robot_points = 0;         // points on the robot (their rays clear space)
  size_t held_colour_removed = 0;  // points of the held object's colour dropped
  TablePlane plane;                // the table top as this view saw it
  size_t table_points = 0;
  double noise = 0.0;  // the depth noise as the object cloud has it (planeNoise)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // the rays' (the depth camera)
  // The map's update: surface points, and points whose ray only clears (the table, put on
  // its plane; the robot; the ray ends of pixels without a return).
  std::vector<Eigen::Vector3d> hits, clear_only;
  CloudRGB::Ptr objects;                 // coloured points above the table, voxelized
  std::map<std::string, size_t> counts;  // of `objects` per colour class
};

// The view's cloud (depthToCloud of the frames' average, coloured by the RGB camera),
// corrected by what it sees of the table and the robot (sensor.correct_view), without the
// robot and the held object, split into the table and what is above it.
ProcessedView processView(const ViewInput& in, const SensorConfig& sensor,
                          const ViewSettings& settings);

// The view into the map; then the space the robot and the object it holds fill is free, even
// where no ray reached it (else the planner finds the robot in collision with its own unseen
// volume).
void insertView(const ProcessedView& view, const std::vector<Primitive>& robot,
                const std::vector<Primitive>& held, const ViewSettings& settings,
                OccupancyMap* map);

// The sensor's object cloud after the view: with clear_previous, the view's points alone;
// else its points moved by the view's correction change (they were put into the world with
// `prior`), less what the view sees past (it has moved away; `stale` counts them), merged
// with the view's and voxelized.
void mergeView(const ProcessedView& view, const Eigen::Isometry3d& prior, bool clear_previous,
               const SensorConfig& sensor, CloudRGB::Ptr* cloud, size_t* stale);

// locate's parameters for an object cloud of the sensor: its decision distance from the
// views' depth noise, the table plane they saw ((a, b, c, d); zero: none) as the support.
// Whether a processed view is too noisy to be used: its table plane fitted on at least
// kNoiseTablePoints points whose depth noise exceeds sensor.max_table_noise (0: no bound);
// why says so. A view with too little table in it is never judged.
constexpr size_t kNoiseTablePoints = 2000;
bool tooNoisy(const ProcessedView& view, const SensorConfig& sensor, std::string* why);

LocateParams viewLocateParams(const SensorConfig& sensor, double noise,
                              const Eigen::Vector4d& support);

}  // namespace euroc_vision
