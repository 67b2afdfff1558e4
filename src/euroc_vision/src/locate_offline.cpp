// locate_offline: the node's locate on a saved object cloud, without ROS (for iterating on
// clouds that the vision benchmark dumped with --dump).
//   locate_offline DESCRIPTION.yaml CLOUD.pcd OBJECT scene|tcp VX VY VZ [NAME=VALUE ...]
// NAME=VALUE overrides a LocateParams field (yaw_seeds, seed_keep, seed_accept_inliers,
// seed_accept_fitness, max_dense_points, icp_iterations, axis_seeds, box_yaw_seeds,
// ransac_iterations, inlier_threshold, decision_threshold, unreliable_normal_curvature,
// model_spacing, icp_model_spacing, outline_iterations, outline_shift, outline_max_distance,
// outline_score_margin, outline_face_cos, outline_face_share, rest_snap_angle,
// rest_contact_distance, rest_score_margin, rest_iterations, rest_outline, seed) and
// support=A,B,C,D the support plane (A x + B y + C z + D = 0, (A, B, C) its upward normal).
// CLOUD.pcd: ASCII PCD with fields x y z rgb (rgb a packed float). Prints one line:
//   status inlier_ratio fitness seconds m00 m01 ... m23 (row-major 3x4 of the pose)
// and on stderr the message and the symmetries (x,y,z,w quaternions, then the axis).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include "euroc_vision/filters.h"
#include "euroc_vision/locate.h"
#include "euroc_vision/shapes.h"

using namespace euroc_vision;

int main(int argc, char** argv) {
  if (argc < 8) {
    std::cerr << "usage: locate_offline DESCRIPTION.yaml CLOUD.pcd OBJECT scene|tcp VX VY VZ\n";
    return 2;
  }
  std::ifstream fd(argv[1]);
  std::stringstream text;
  text << fd.rdbuf();
  SceneDescription desc;
  std::string error;
  if (!parseDescription(text.str(), &desc, &error)) {
    std::cerr << error << "\n";
    return 1;
  }
  auto it = desc.objects.find(argv[3]);
  if (it == desc.objects.end()) {
    std::cerr << "unknown object\n";
    return 1;
  }
  const auto classes = colorClasses(desc, 25.0, 0.45, 0.15);
  const ColorClass& cls = classes.at(it->second.color_hex);
  std::ifstream fc(argv[2]);
  std::string line;
  bool data = false;
  CloudRGB colour;
  while (std::getline(fc, line)) {
    if (!data) {
      data = line.rfind("DATA", 0) == 0;
      continue;
    }
    std::istringstream is(line);
    float x, y, z;
    std::string token;
    if (!(is >> x >> y >> z >> token)) continue;
    // An integer: the packed colour's bits (TYPE U); else a float (strtof, not >>: a packed
    // colour is often a denormal float, which >> rejects).
    uint32_t rgb;
    if (token.find_first_of(".eEnN") == std::string::npos) {
      rgb = static_cast<uint32_t>(std::strtoul(token.c_str(), nullptr, 10));
    } else {
      const float rgbf = std::strtof(token.c_str(), nullptr);
      std::memcpy(&rgb, &rgbf, 4);
    }
    PointRGB p;
    p.x = x;
    p.y = y;
    p.z = z;
    p.r = (rgb >> 16) & 255;
    p.g = (rgb >> 8) & 255;
    p.b = rgb & 255;
    if (inColorClass(cls, p.r, p.g, p.b)) colour.push_back(p);
  }
  const bool tcp = std::string(argv[4]) == "tcp";
  const Eigen::Vector3d view(std::atof(argv[5]), std::atof(argv[6]), std::atof(argv[7]));
  const auto t0 = std::chrono::steady_clock::now();
  LocateParams params = defaultLocateParams(tcp);
  for (int i = 8; i < argc; ++i) {
    const std::string kv = argv[i];
    const auto eq = kv.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = kv.substr(0, eq);
    const double v = std::atof(kv.c_str() + eq + 1);
    if (k == "support") {  // a,b,c,d: the plane a x + b y + c z + d = 0, (a, b, c) up
      double s[4];
      if (std::sscanf(kv.c_str() + eq + 1, "%lf,%lf,%lf,%lf", &s[0], &s[1], &s[2], &s[3]) != 4) {
        std::cerr << "support=a,b,c,d: four numbers\n";
        return 2;
      }
      params.support_normal = Eigen::Vector3d(s[0], s[1], s[2]);
      params.support_offset = s[3];
      continue;
    }
    if (k == "yaw_seeds")
      params.yaw_seeds = static_cast<int>(v);
    else if (k == "seed_keep")
      params.seed_keep = static_cast<int>(v);
    else if (k == "seed_accept_inliers")
      params.seed_accept_inliers = v;
    else if (k == "seed_accept_fitness")
      params.seed_accept_fitness = v;
    else if (k == "max_dense_points")
      params.max_dense_points = static_cast<int>(v);
    else if (k == "icp_iterations")
      params.icp_iterations = static_cast<int>(v);
    else if (k == "axis_seeds")
      params.axis_seeds = v != 0.0;
    else if (k == "box_yaw_seeds")
      params.box_yaw_seeds = v != 0.0;
    else if (k == "ransac_iterations")
      params.ransac_iterations = static_cast<int>(v);
    else if (k == "inlier_threshold")
      params.inlier_threshold = v;
    else if (k == "decision_threshold")
      params.decision_threshold = v;
    else if (k == "unreliable_normal_curvature")
      params.unreliable_normal_curvature = v;
    else if (k == "model_spacing")
      params.model_spacing = v;
    else if (k == "icp_model_spacing")
      params.icp_model_spacing = v;
    else if (k == "outline_iterations")
      params.outline_iterations = static_cast<int>(v);
    else if (k == "outline_shift")
      params.outline_shift = static_cast<int>(v);
    else if (k == "outline_max_distance")
      params.outline_max_distance = v;
    else if (k == "outline_score_margin")
      params.outline_score_margin = v;
    else if (k == "outline_face_cos")
      params.outline_face_cos = v;
    else if (k == "outline_face_share")
      params.outline_face_share = v;
    else if (k == "rest_snap_angle")
      params.rest_snap_angle = v;
    else if (k == "rest_contact_distance")
      params.rest_contact_distance = v;
    else if (k == "rest_score_margin")
      params.rest_score_margin = v;
    else if (k == "rest_iterations")
      params.rest_iterations = static_cast<int>(v);
    else if (k == "rest_outline")
      params.rest_outline = v != 0.0;
    else if (k == "seed")
      params.seed = static_cast<unsigned>(v);
    else
      std::cerr << "unknown parameter " << k << "\n";
  }
  const LocateResult r = locateObject(colour, it->second, view, params);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << r.status << " " << r.inlier_ratio << " " << r.fitness << " " << secs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) std::cout << " " << r.pose.matrix()(i, j);
  std::cout << "\n";
  std::cerr << colour.size() << " colour points; " << r.message
            << (r.rested              ? " (rested)"
                : r.rest_note.empty() ? ""
                                      : " (not rested: " + r.rest_note + ")")
            << "\n";
  // The symmetries the node would report (for errors modulo them).
  const Symmetries sym = findSymmetries(it->second.shapes);
  std::cerr << "symmetries:";
  for (const auto& q : sym.discrete)
    std::cerr << " " << q.x() << "," << q.y() << "," << q.z() << "," << q.w();
  const Eigen::Vector3d& a = sym.continuous_axis;
  std::cerr << " axis " << a.x() << "," << a.y() << "," << a.z() << "\n";
  return 0;
}
