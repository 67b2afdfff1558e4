// The parts of the public task description (YAML on /euroc/description) that vision needs:
// the table size and each object's colour and shape list.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <map>
#include <string>
#include <vector>

namespace euroc_vision {

// One primitive of an object's shape list, in the object's own frame.
struct Shape {
  enum Type { BOX, CYLINDER, SPHERE };
  Type type = BOX;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          // BOX: full edge lengths
  double radius = 0.0;                                     // CYLINDER, SPHERE
  double length = 0.0;                                     // CYLINDER (along its local z)
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // shape frame in the object frame
};

struct ObjectSpec {
  std::string name;
  std::string color_hex;  // normalised: six lower-case hex digits
  std::array<uint8_t, 3> rgb{{0, 0, 0}};
  std::vector<Shape> shapes;
};

struct SceneDescription {
  double table_size_x = 2.0;
  double table_size_y = 2.0;
  std::map<std::string, ObjectSpec> objects;
};

// [x, y, z, roll, pitch, yaw], URDF convention R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Isometry3d poseFromXyzRpy(const std::array<double, 6>& v);

// Parses the description YAML. Returns false (and a message naming the key) on malformed
// input; objects with unusable entries make the whole parse fail.
bool parseDescription(const std::string& yaml_text, SceneDescription* out, std::string* error);

}  // namespace euroc_vision
