// Cloud filters: robot self-filter, table separation, cropping, voxelization, HSV colour split.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "euroc_vision/description.h"
#include "euroc_vision/types.h"

namespace euroc_vision {

// A collision primitive in the world frame (a robot link's geometry, a held object).
struct Primitive {
  Shape::Type type = Shape::BOX;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // primitive centre, world
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          // BOX full edges
  double radius = 0.0;                                     // CYLINDER, SPHERE
  double length = 0.0;                                     // CYLINDER along local z
};

// True when p lies inside the primitive grown by `margin` on every side.
bool insidePrimitive(const Primitive& prim, const Eigen::Vector3d& p, double margin);

// The points outside every primitive (grown by margin); those inside go to `inside` if given.
CloudRGB::Ptr removeInside(const CloudRGB& in, const std::vector<Primitive>& prims, double margin,
                           CloudRGB* inside = nullptr);

// The points inside the axis-aligned box [lo, hi].
CloudRGB::Ptr cropBox(const CloudRGB& in, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

// Voxel-grid filter (centroid per occupied voxel of edge `leaf`); colours are averaged.
CloudRGB::Ptr voxelize(const CloudRGB& in, double leaf);

// The table top: the plane a*x + b*y + c*z + d = 0 (unit normal, c > 0).
struct TablePlane {
  Eigen::Vector4d coefficients{0.0, 0.0, 1.0, 0.0};
  bool fitted = false;  // false: the nominal z = 0 was kept
  size_t inliers = 0;
};

// Fits the table plane by RANSAC to the points within |z| < band of the nominal table top
// (z = 0) and inside its extent (sx by sy around the origin); keeps z = 0 when fewer than
// min_inliers fit or the fitted normal is more than max_tilt (rad) off vertical.
TablePlane fitTablePlane(const CloudRGB& in, double sx, double sy, double band, double threshold,
                         size_t min_inliers, double max_tilt);

// Splits into the points more than `height` above the plane (above) and the rest within
// the table's extent (+ margin) (table); points below the table plane outside its extent
// go to `above` too (they are the floor or the robot, handled by the caller's bounds).
void splitTable(const CloudRGB& in, const TablePlane& plane, double height, double sx, double sy,
                CloudRGB* above, CloudRGB* table);

// The depth noise of a view as its object cloud has it: the robust standard deviation
// (1.4826 x the median absolute deviation) of the table points' distances to the plane,
// after voxelizing them at `leaf` as the object cloud is (which averages pixels). 0 when
// fewer than min_points voxels remain.
double planeNoise(const CloudRGB& table, const TablePlane& plane, double leaf, size_t min_points);

// Radius of the smallest sphere about the primitive's centre that holds it.
double boundingRadius(const Primitive& prim);

// Signed distance of p to the primitive's surface (negative inside).
double primitiveDistance(const Primitive& prim, const Eigen::Vector3d& p);

// A rigid correction of a view's world frame (what the camera's believed pose is off by)
// from what the view sees of bodies it knows: the table top (z = 0) and the robot's
// primitives at tf. Robust Gauss-Newton with damping towards `prior` (so that what the
// view does not constrain, e.g. x, y and yaw when it sees no robot, stays as before).
struct ViewCorrectionParams {
  double robot_band = 0.08;    // m: points this near the believed robot are robot points
  double table_band = 0.03;    // m: points with |z| below this (inside the table) are table
  double table_inset = 0.05;   // m: table points only this far inside its edges
  double trim = 0.02;          // m: residuals beyond are outliers (after the first steps)
  int max_points = 3000;       // of each kind
  int min_robot_points = 300;  // fewer: the robot does not constrain the correction
  int iterations = 15;
  double max_translation = 0.2;  // m: a correction moving the workspace more is refused
  double max_rotation = 0.1;     // rad
  double min_improvement = 0.8;  // robot rms after / before must be below this
  double max_robot_rms = 0.007;  // m: and the robot's rms after below this
};
struct ViewCorrection {
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();  // world <- believed world
  bool ok = false;
  int robot_points = 0, table_points = 0;
  double robot_rms_before = 0.0, robot_rms_after = 0.0;  // of the inliers, m
  double table_rms_before = 0.0, table_rms_after = 0.0;
  std::string why;
};
ViewCorrection fitViewCorrection(const CloudRGB& cloud, const std::vector<Primitive>& robot,
                                 double table_sx, double table_sy, const Eigen::Isometry3d& prior,
                                 const ViewCorrectionParams& params);

// The TCP cameras' mount error as it shows in an estimate: a point that the cameras see at
// q (TCP frame, the object's true place) is put at q + offset (what a hidden offset or
// turn of the camera mount does at close range, ~0.3 m). It cancels between views of one
// object from TCP poses turned against each other: estimate_i = o + R_i * offset (world,
// R_i the TCP's orientation at view i).
struct MountSighting {
  Eigen::Isometry3d T_world_tcp = Eigen::Isometry3d::Identity();
  Eigen::Vector3d object = Eigen::Vector3d::Zero();  // the estimate, no offset taken out
};

// From groups of such estimates (each group: one static object seen from several TCP
// poses; o_k unknown per group), the offset by least squares in the directions the turns
// make observable: with the object's place eliminated, N = sum (R_i - mean R)^T (R_i - mean
// R) over each group; an eigen-direction counts if sqrt(2 * eigenvalue) >= min_turn (for
// two views: the singular value of R_a - R_b; half a turn about the vertical: 2 in the
// TCP's x and y, 0 along the axis of the turn; a tilt by t about a horizontal axis adds
// 2 sin(t / 2) along the look). The others stay 0. `observable` (optional): how many
// directions counted. False (offset untouched) when none counts or the offset found is
// longer than max_offset (an object moved in between, or another one was found).
bool estimateMountOffset(const std::vector<std::vector<MountSighting>>& groups, double min_turn,
                         double max_offset, Eigen::Vector3d* offset, int* observable = nullptr);

// HSV with h in degrees [0, 360), s and v in [0, 1].
struct Hsv {
  double h, s, v;
};
Hsv rgbToHsv(uint8_t r, uint8_t g, uint8_t b);

// A colour class: hue window around a target hue, minimum saturation and value.
struct ColorClass {
  std::string hex;
  double hue = 0.0;
  double hue_tolerance = 25.0;
  double min_saturation = 0.45;
  double min_value = 0.15;
};

// One class per distinct object colour of the description. The hue tolerance is the
// smaller of `max_tolerance` and 0.45 x the hue gap to the nearest other class (or to the
// nearest of the six named colours, whichever is nearer). Colours without saturation
// (grey) get no class.
std::map<std::string, ColorClass> colorClasses(const SceneDescription& desc, double max_tolerance,
                                               double min_saturation, double min_value);

bool inColorClass(const ColorClass& c, uint8_t r, uint8_t g, uint8_t b);

// The points of `in` but those of colour class `cls` within `radius` of `centre`: what the
// camera sees of a held object whose real pose in the fingers is off its model (a handle
// turned about the grasp axis by its weight), which removeInside of the model misses.
CloudRGB::Ptr removeColourNear(const CloudRGB& in, const ColorClass& cls,
                               const Eigen::Vector3d& centre, double radius);

// The cloud split by colour class (keyed by hex); points in no class are dropped.
std::map<std::string, CloudRGB::Ptr> splitByColor(const CloudRGB& in,
                                                  const std::map<std::string, ColorClass>& classes);

}  // namespace euroc_vision
