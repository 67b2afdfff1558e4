// locate_offline: the node's locate on a saved object cloud, without ROS (for iterating on
// clouds that the vision benchmark dumped with --dump).
//   locate_offline DESCRIPTION.yaml CLOUD.pcd OBJECT scene|tcp VX VY VZ [NAME=VALUE ...]
// NAME=VALUE overrides a LocateParams field (yaw_seeds, seed_keep, seed_accept_inliers,
// seed_accept_fitness, max_dense_points, icp_iterations, axis_seeds, box_yaw_seeds,
// ransac_iterations, inlier_threshold, decision_threshold, unreliable_normal_curvature,
// model_spacing, icp_model_spacing, outline_iterations, outline_shift, outline_max_distance,
// outline_score_margin, outline_face_cos, outline_face_share, rest_snap_angle,
// rest_contact_distance, rest_score_margin, rest_iterations, rest_outline, seed),
// icp_impl=own|pcl (whose ICP refines) and support=A,B,C,D the support plane
// (A x + B y + C z + D = 0, (A, B, C) its upward normal).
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

#include "euroc_vision/config.h"
#include "euroc_vision/filters.h"
#include "euroc_vision/locate.h"
#include "euroc_vision/shapes.h"

using namespace euroc_vision;

namespace {

// The description of DESCRIPTION.yaml; false (the error on stderr) if it does not parse.
bool loadDescription(const char* path, SceneDescription* desc) {
  std::ifstream fd(path);
  std::stringstream text;
  text << fd.rdbuf();
  std::string error;
  if (parseDescription(text.str(), desc, &error)) return true;
  std::cerr << error << "\n";
  return false;
}

// The points of the ASCII PCD (x y z rgb) whose colour is in the class.
CloudRGB readColourCloud(const char* path, const ColorClass& cls) {
  std::ifstream fc(path);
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
  return colour;
}

// The LocateParams field `k` set to v; false if there is no such field.
bool setParam(const std::string& k, double v, LocateParams* params) {
  LocateParams& p = *params;
  if (k == "yaw_seeds")
    p.yaw_seeds = static_cast<int>(v);
  else if (k == "seed_keep")
    p.seed_keep = static_cast<int>(v);
  else if (k == "seed_accept_inliers")
    p.seed_accept_inliers = v;
  else if (k == "seed_accept_fitness")
    p.seed_accept_fitness = v;
  else if (k == "max_dense_points")
    p.max_dense_points = static_cast<int>(v);
  else if (k == "icp_iterations")
    p.icp_iterations = static_cast<int>(v);
  else if (k == "axis_seeds")
    p.axis_seeds = v != 0.0;
  else if (k == "box_yaw_seeds")
    p.box_yaw_seeds = v != 0.0;
  else if (k == "ransac_iterations")
    p.ransac_iterations = static_cast<int>(v);
  else if (k == "inlier_threshold")
    p.inlier_threshold = v;
  else if (k == "decision_threshold")
    p.decision_threshold = v;
  else if (k == "unreliable_normal_curvature")
    p.unreliable_normal_curvature = v;
  else if (k == "model_spacing")
    p.model_spacing = v;
  else if (k == "icp_model_spacing")
    p.icp_model_spacing = v;
  else if (k == "outline_iterations")
    p.outline_iterations = static_cast<int>(v);
  else if (k == "outline_shift")
    p.outline_shift = static_cast<int>(v);
  else if (k == "outline_max_distance")
    p.outline_max_distance = v;
  else if (k == "outline_score_margin")
    p.outline_score_margin = v;
  else if (k == "outline_face_cos")
    p.outline_face_cos = v;
  else if (k == "outline_face_share")
    p.outline_face_share = v;
  else if (k == "rest_snap_angle")
    p.rest_snap_angle = v;
  else if (k == "rest_contact_distance")
    p.rest_contact_distance = v;
  else if (k == "rest_score_margin")
    p.rest_score_margin = v;
  else if (k == "rest_iterations")
    p.rest_iterations = static_cast<int>(v);
  else if (k == "rest_outline")
    p.rest_outline = v != 0.0;
  else if (k == "seed")
    p.seed = static_cast<unsigned>(v);
  else
    return false;
  return true;
}

// The NAME=VALUE arguments applied to params (an unknown name is named on stderr); false
// if support= is not four numbers or icp_impl= neither own nor pcl.
bool applyOverrides(int argc, char** argv, int first, LocateParams* params) {
  for (int i = first; i < argc; ++i) {
    const std::string kv = argv[i];
    const auto eq = kv.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = kv.substr(0, eq);
    const double v = std::atof(kv.c_str() + eq + 1);
    if (k == "support") {  // a,b,c,d: the plane a x + b y + c z + d = 0, (a, b, c) up
      double s[4];
      if (std::sscanf(kv.c_str() + eq + 1, "%lf,%lf,%lf,%lf", &s[0], &s[1], &s[2], &s[3]) != 4) {
        std::cerr << "support=a,b,c,d: four numbers\n";
        return false;
      }
      params->support_normal = Eigen::Vector3d(s[0], s[1], s[2]);
      params->support_offset = s[3];
      continue;
    }
    if (k == "icp_impl") {  // own | pcl
      params->icp_impl = kv.substr(eq + 1);
      if (params->icp_impl != "own" && params->icp_impl != "pcl") {
        std::cerr << "icp_impl=own|pcl\n";
        return false;
      }
      continue;
    }
    if (!setParam(k, v, params)) std::cerr << "unknown parameter " << k << "\n";
  }
  return true;
}

// The result line on stdout; the message and the symmetries the node would report (for
// errors modulo them) on stderr.
void printResult(const LocateResult& r, double secs, size_t colour_points, const ObjectSpec& obj) {
  std::cout << r.status << " " << r.inlier_ratio << " " << r.fitness << " " << secs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) std::cout << " " << r.pose.matrix()(i, j);
  std::cout << "\n";
  std::cerr << colour_points << " colour points; " << r.message
            << (r.rested              ? " (rested)"
                : r.rest_note.empty() ? ""
                                      : " (not rested: " + r.rest_note + ")")
            << "\n";
  const Symmetries sym = findSymmetries(obj.shapes);
  std::cerr << "symmetries:";
  for (const auto& q : sym.discrete)
    std::cerr << " " << q.x() << "," << q.y() << "," << q.z() << "," << q.w();
  const Eigen::Vector3d& a = sym.continuous_axis;
  std::cerr << " axis " << a.x() << "," << a.y() << "," << a.z() << "\n";
}

// The node's colour thresholds from its config file (EUROC_VISION_CONFIG, the package's
// config/vision.yaml), so that the tool splits colours as the node does.
bool colourThresholds(double* hue, double* saturation, double* value) {
  ConfigDefaults config;
  std::string error;
  if (!loadConfigDefaults(EUROC_VISION_CONFIG, &config, &error)) {
    std::cerr << error << "\n";
    return false;
  }
  const bool ok = config.count("hue_tolerance") && config.count("min_saturation") &&
                  config.count("min_value") && parseConfigValue(config["hue_tolerance"], hue) &&
                  parseConfigValue(config["min_saturation"], saturation) &&
                  parseConfigValue(config["min_value"], value);
  if (!ok)
    std::cerr << EUROC_VISION_CONFIG << ": no valid hue_tolerance, min_saturation, min_value\n";
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 8) {
    std::cerr << "usage: locate_offline DESCRIPTION.yaml CLOUD.pcd OBJECT scene|tcp VX VY VZ\n";
    return 2;
  }
  SceneDescription desc;
  if (!loadDescription(argv[1], &desc)) return 1;
  auto it = desc.objects.find(argv[3]);
  if (it == desc.objects.end()) {
    std::cerr << "unknown object\n";
    return 1;
  }
  double hue = 0.0, saturation = 0.0, value = 0.0;
  if (!colourThresholds(&hue, &saturation, &value)) return 1;
  const auto classes = colorClasses(desc, hue, saturation, value);
  const CloudRGB colour = readColourCloud(argv[2], classes.at(it->second.color_hex));
  const bool tcp = std::string(argv[4]) == "tcp";
  const Eigen::Vector3d view(std::atof(argv[5]), std::atof(argv[6]), std::atof(argv[7]));
  const auto t0 = std::chrono::steady_clock::now();
  LocateParams params = defaultLocateParams(tcp);
  if (!applyOverrides(argc, argv, 8, &params)) return 2;
  const LocateResult r = locateObject(colour, it->second, view, params);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  printResult(r, secs, colour.size(), it->second);
  return 0;
}
