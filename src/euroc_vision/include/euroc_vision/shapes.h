// Model clouds and symmetries from an object's shape list.
#pragma once

#include <vector>

#include "euroc_vision/description.h"
#include "euroc_vision/types.h"

namespace euroc_vision {

// Samples the outer surface of the compound at about `spacing` metres, in the object frame,
// with outward unit normals. Surface points inside (or within `merge_margin` of) another
// primitive of the same compound are dropped (the faces where parts touch are never seen).
CloudN::Ptr modelCloud(const std::vector<Shape>& shapes, double spacing,
                       double merge_margin = 0.002);

// Axis-aligned bounds of the compound in the object frame.
void shapeBounds(const std::vector<Shape>& shapes, Eigen::Vector3d* lo, Eigen::Vector3d* hi);

// Diameter of the compound's bounding sphere about the centre of its bounds.
double shapeDiameter(const std::vector<Shape>& shapes);

struct Symmetries {
  // Rotations about the object origin (object frame) that map the shape onto itself,
  // the identity excluded.
  std::vector<Eigen::Quaterniond> discrete;
  // Unit axis of continuous symmetry through the origin; zero if none.
  Eigen::Vector3d continuous_axis = Eigen::Vector3d::Zero();
};

// Tests the 24 rotations of the cube group (axis-aligned in the object frame) and the axes
// of the compound's cylinders (and x, y, z) for continuous symmetry, by mapping a dense
// model cloud onto itself (largest nearest-neighbour distance below `tolerance`).
Symmetries findSymmetries(const std::vector<Shape>& shapes, double tolerance = 0.002);

// The directions (object frame, unit) that can point straight up while the object rests on
// a plane: the face normals of its boxes and the axes of its cylinders, both ways (`fixed`),
// and any direction across a cylinder's axis (`across`: the axes; a cylinder lying down).
struct RestDirections {
  std::vector<Eigen::Vector3d> fixed;
  std::vector<Eigen::Vector3d> across;
};
RestDirections restDirections(const std::vector<Shape>& shapes);

// The rest direction nearest to `up` (object frame, unit): the angle between them (rad) and
// the direction in `nearest`; infinity (and `nearest` untouched) when there is none.
double nearestRestDirection(const RestDirections& rest, const Eigen::Vector3d& up,
                            Eigen::Vector3d* nearest);

// The 24 proper rotations that map the axis-aligned cube onto itself.
std::vector<Eigen::Matrix3d> cubeRotations();

}  // namespace euroc_vision
