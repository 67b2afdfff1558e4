// gtest on the ROS-free core of euroc_vision.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <tuple>

#include "euroc_vision/cloud.h"
#include "euroc_vision/description.h"
#include "euroc_vision/filters.h"
#include "euroc_vision/locate.h"
#include "euroc_vision/occupancy_map.h"
#include "euroc_vision/shapes.h"
#include "map_reference.h"
#include "synthetic_views.h"

using namespace euroc_vision;

namespace {

// What a camera whose believed pose is off by E (true = E * believed) makes of the true
// points: E^-1 * truth.
CloudRGB believedView(const std::vector<Eigen::Vector3d>& truth, const Eigen::Isometry3d& E) {
  CloudRGB seen;
  for (const auto& p : truth) {
    const Eigen::Vector3d q = E.inverse() * p;
    PointRGB pt;
    pt.x = q.x();
    pt.y = q.y();
    pt.z = q.z();
    seen.push_back(pt);
  }
  return seen;
}

Intrinsics camera(int w, int h, double hfov) {
  Intrinsics k;
  k.width = w;
  k.height = h;
  k.fx = k.fy = w / (2 * std::tan(hfov / 2));
  k.cx = w / 2.0;
  k.cy = h / 2.0 - 1;
  return k;
}

// Optical frame looking straight down from height h above (x0, y0): z_opt = -z_world.
Eigen::Isometry3d lookingDown(double x0, double y0, double h) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = Eigen::Vector3d(x0, y0, h);
  return T;
}

Shape box(double sx, double sy, double sz, const std::array<double, 6>& pose = {}) {
  Shape s;
  s.type = Shape::BOX;
  s.size = Eigen::Vector3d(sx, sy, sz);
  s.pose = poseFromXyzRpy(pose);
  return s;
}

Shape cylinder(double r, double l, const std::array<double, 6>& pose = {}) {
  Shape s;
  s.type = Shape::CYLINDER;
  s.radius = r;
  s.length = l;
  s.pose = poseFromXyzRpy(pose);
  return s;
}

// The rotation angle (deg) between two orientations, minimised over the symmetries.
double angleModulo(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb, const Symmetries& sym) {
  std::vector<Eigen::Matrix3d> group{Eigen::Matrix3d::Identity()};
  for (const auto& q : sym.discrete) group.push_back(q.toRotationMatrix());
  double best = 1e9;
  for (const auto& S : group) {
    const Eigen::Matrix3d D = Ra.transpose() * Rb * S;
    double a;
    if (sym.continuous_axis.norm() > 0.5) {
      const Eigen::Vector3d ax = sym.continuous_axis;
      a = std::acos(std::clamp((D * ax).dot(ax), -1.0, 1.0));
    } else {
      a = Eigen::AngleAxisd(D).angle();
    }
    best = std::min(best, a);
  }
  return best * 180.0 / M_PI;
}

// A noisy partial view of the model at T_world_obj from viewpoint: front-facing points
// (exact visibility for a convex shape) with Gaussian noise along the line of sight.
CloudRGB view(const std::vector<Shape>& shapes, const Eigen::Isometry3d& T,
              const Eigen::Vector3d& viewpoint, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  CloudN::Ptr m = modelCloud(shapes, 0.002);
  CloudRGB out;
  for (const auto& p : *m) {
    const Eigen::Vector3d w = T * Eigen::Vector3d(p.x, p.y, p.z);
    const Eigen::Vector3d n = T.linear() * Eigen::Vector3d(p.normal_x, p.normal_y, p.normal_z);
    const Eigen::Vector3d ray = (w - viewpoint).normalized();
    if (n.dot(-ray) < 0.1) continue;
    const Eigen::Vector3d q = w + noise(rng) * ray;
    PointRGB pt;
    pt.x = q.x();
    pt.y = q.y();
    pt.z = q.z();
    pt.r = 255;
    pt.g = pt.b = 0;
    out.push_back(pt);
  }
  return out;
}

}  // namespace

TEST(DepthToCloud, PlaneDeprojectsOntoThePlane) {
  const Intrinsics k = camera(64, 48, 1.047);
  DepthImage d;
  d.width = 64;
  d.height = 48;
  d.data.assign(64 * 48, 0.8f);
  d.data[5] = std::nanf("");
  const Eigen::Isometry3d T = lookingDown(0.1, -0.2, 0.8);
  CloudRGB::Ptr c =
      depthToCloud(d, k, T, nullptr, nullptr, Eigen::Isometry3d::Identity(), 0.05, 5.0, 0.01);
  ASSERT_EQ(c->size(), 64u * 48 - 1);
  for (const auto& p : *c) EXPECT_NEAR(p.z, 0.0, 1e-6);
  // The principal point deprojects straight below the camera.
  const auto& p = (*c)[static_cast<size_t>(k.cy) * 64 + static_cast<size_t>(k.cx) - 1];
  EXPECT_NEAR(p.x, 0.1, 1e-6);
  EXPECT_NEAR(p.y, -0.2, 1e-6);
}

TEST(DepthToCloud, StalePointsSeenThroughAreDropped) {
  // A camera 0.8 m above the table sees the bare table (z = 0) now; an earlier cloud holds a
  // point 5 cm above the table in view (the object has gone: dropped), one on the table
  // (confirmed: kept), one under a new 0.3 m high box (hidden behind it: kept) and one
  // outside the view (kept).
  const Intrinsics k = camera(64, 48, 1.047);
  DepthImage d;
  d.width = 64;
  d.height = 48;
  d.data.assign(64 * 48, 0.8f);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 20; ++u) d.data[v * 64 + u] = 0.5f;  // the box, left part of the image
  const Eigen::Isometry3d T = lookingDown(0.0, 0.0, 0.8);
  auto pointAt = [&](int u, int v, double z) {
    const double depth = 0.8 - z;
    const Eigen::Vector3d q((u - k.cx) / k.fx * depth, (v - k.cy) / k.fy * depth, depth);
    const Eigen::Vector3d w = T * q;
    PointRGB p;
    p.x = w.x();
    p.y = w.y();
    p.z = w.z();
    return p;
  };
  CloudRGB old;
  old.push_back(pointAt(40, 24, 0.05));  // seen through
  old.push_back(pointAt(45, 30, 0.0));   // on the table
  old.push_back(pointAt(8, 24, 0.05));   // behind the box
  PointRGB far;
  far.x = 3.0;
  far.y = 0.0;
  far.z = 0.0;
  old.push_back(far);
  size_t dropped = 0;
  CloudRGB::Ptr kept = removeSeenThrough(old, d, k, T, 0.05, 1.5, 0.015, 0.005, &dropped);
  EXPECT_EQ(dropped, 1u);
  ASSERT_EQ(kept->size(), 3u);
  EXPECT_NEAR((*kept)[0].z, 0.0, 1e-6);
  EXPECT_NEAR((*kept)[1].z, 0.05, 1e-6);
  EXPECT_NEAR((*kept)[2].x, 3.0, 1e-6);
}

TEST(DepthToCloud, ColourFromTheOffsetRgbCamera) {
  // The RGB camera 4 cm beside the depth camera sees red where world x < 0, blue elsewhere.
  const Intrinsics k = camera(160, 120, 1.047);
  const Eigen::Isometry3d T_world_depth = lookingDown(0.0, 0.0, 0.6);
  Eigen::Isometry3d T_depth_rgb = Eigen::Isometry3d::Identity();
  T_depth_rgb.translation() = Eigen::Vector3d(0.04, 0.0, 0.0);
  const Eigen::Isometry3d T_world_rgb = T_world_depth * T_depth_rgb;
  RgbImage rgb;
  rgb.width = 160;
  rgb.height = 120;
  rgb.data.resize(160 * 120 * 3);
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) {
      const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d w = T_world_rgb * (ray * 0.6);
      uint8_t* c = &rgb.data[(v * 160 + u) * 3];
      c[0] = w.x() < 0 ? 255 : 0;
      c[1] = 0;
      c[2] = w.x() < 0 ? 0 : 255;
    }
  DepthImage d;
  d.width = 160;
  d.height = 120;
  d.data.assign(160 * 120, 0.6f);
  CloudRGB::Ptr c =
      depthToCloud(d, k, T_world_depth, &rgb, &k, T_depth_rgb.inverse(), 0.05, 5.0, 0.01);
  size_t coloured = 0, wrong = 0;
  for (const auto& p : *c) {
    if (p.r == 0 && p.b == 0) continue;
    ++coloured;
    if (std::abs(p.x) < 0.006) continue;  // one pixel at 0.6 m
    if ((p.x < 0) != (p.r == 255)) ++wrong;
  }
  EXPECT_GT(coloured, c->size() * 8 / 10);
  EXPECT_EQ(wrong, 0u);
}

TEST(DepthToCloud, AverageKeepsPixelsSeenOften) {
  DepthImage a, b;
  a.width = b.width = 2;
  a.height = b.height = 1;
  a.data = {1.0f, std::nanf("")};
  b.data = {3.0f, 2.0f};
  DepthImage m = averageDepth({a, b}, 2);
  EXPECT_FLOAT_EQ(m.data[0], 2.0f);
  EXPECT_TRUE(std::isnan(m.data[1]));
}

TEST(Colour, SplitByHsvClasses) {
  SceneDescription desc;
  const std::array<std::string, 3> hex{"ff0000", "ffff00", "0000ff"};
  const std::array<std::array<uint8_t, 3>, 3> rgb{{{255, 0, 0}, {255, 255, 0}, {0, 0, 255}}};
  for (int i = 0; i < 3; ++i) {
    ObjectSpec o;
    o.name = "o" + std::to_string(i);
    o.color_hex = hex[i];
    o.rgb = rgb[i];
    desc.objects[o.name] = o;
  }
  auto classes = colorClasses(desc, 25.0, 0.45, 0.15);
  ASSERT_EQ(classes.size(), 3u);
  EXPECT_NEAR(classes["ffff00"].hue, 60.0, 1e-9);
  CloudRGB c;
  auto add = [&](uint8_t r, uint8_t g, uint8_t b) {
    PointRGB p;
    p.r = r;
    p.g = g;
    p.b = b;
    c.push_back(p);
  };
  add(140, 12, 10);    // shaded red
  add(250, 240, 20);   // yellow
  add(15, 20, 200);    // blue
  add(128, 128, 128);  // grey table
  add(255, 128, 0);    // orange: between red and yellow, in neither
  add(0, 255, 0);      // green: no object has it
  auto split = splitByColor(c, classes);
  EXPECT_EQ(split["ff0000"]->size(), 1u);
  EXPECT_EQ(split["ffff00"]->size(), 1u);
  EXPECT_EQ(split["0000ff"]->size(), 1u);
  EXPECT_EQ(split.size(), 3u);
}

TEST(Description, ParsesObjectsAndRejectsBadShapes) {
  const std::string yaml =
      "table:\n  size: [1.5, 2.5]\nobjects:\n  red_cube:\n    color: 'FF0000'\n    shape:\n"
      "      - {type: box, size: [0.05, 0.05, 0.05], pose: [0, 0, 0, 0, 0, 0]}\n"
      "  blue_handle:\n    color: 0000ff\n    shape:\n      - type: cylinder\n        radius: "
      "0.01\n"
      "        length: 0.25\n        pose: [0.0, 0.0, 0.0, 0.0, 1.5707963267948966, 0.0]\n";
  SceneDescription d;
  std::string err;
  ASSERT_TRUE(parseDescription(yaml, &d, &err)) << err;
  EXPECT_DOUBLE_EQ(d.table_size_x, 1.5);
  EXPECT_DOUBLE_EQ(d.table_size_y, 2.5);
  ASSERT_EQ(d.objects.size(), 2u);
  EXPECT_EQ(d.objects["red_cube"].color_hex, "ff0000");
  EXPECT_EQ(d.objects["blue_handle"].rgb[2], 255);
  const Eigen::Vector3d axis = d.objects["blue_handle"].shapes[0].pose.linear().col(2);
  EXPECT_NEAR(axis.x(), 1.0, 1e-9);
  EXPECT_FALSE(parseDescription("objects:\n  x:\n    color: red\n    shape: []\n", &d, &err));
  EXPECT_NE(err.find("objects.x.color"), std::string::npos);
  EXPECT_FALSE(
      parseDescription("objects: {x: {color: '00ff00', shape: [{type: cone}]}}", &d, &err));
  EXPECT_FALSE(parseDescription("[unclosed", &d, &err));
}

TEST(Model, CubeSurfaceAndNormals) {
  CloudN::Ptr m = modelCloud({box(0.05, 0.05, 0.05)}, 0.002);
  EXPECT_EQ(m->size(), 6u * 25 * 25);
  for (const auto& p : *m) {
    const Eigen::Vector3d q(p.x, p.y, p.z), n(p.normal_x, p.normal_y, p.normal_z);
    EXPECT_NEAR(q.cwiseAbs().maxCoeff(), 0.025, 1e-6);
    EXPECT_NEAR(n.norm(), 1.0, 1e-6);
    EXPECT_GT(n.dot(q), 0.0);
  }
}

TEST(Model, CompoundsDropHiddenFaces) {
  // The handle: a bar of 2 cm, 25 cm long, between two 5 cm cubes.
  std::vector<Shape> handle{cylinder(0.01, 0.25, {0, 0, 0, 0, M_PI / 2, 0}),
                            box(0.05, 0.05, 0.05, {-0.15, 0, 0, 0, 0, 0}),
                            box(0.05, 0.05, 0.05, {0.15, 0, 0, 0, 0, 0})};
  CloudN::Ptr m = modelCloud(handle, 0.002);
  for (const auto& p : *m) {
    // Nothing on the cubes' inner faces where the bar enters, nothing inside a cube.
    const bool in_cube =
        std::abs(std::abs(p.x) - 0.15) < 0.0249 && std::abs(p.y) < 0.0249 && std::abs(p.z) < 0.0249;
    EXPECT_FALSE(in_cube);
    const bool on_bar_end = std::abs(std::abs(p.x) - 0.125) < 1e-6 && std::hypot(p.y, p.z) < 0.009;
    EXPECT_FALSE(on_bar_end);
  }
  Eigen::Vector3d lo, hi;
  shapeBounds(handle, &lo, &hi);
  EXPECT_NEAR(hi.x(), 0.175, 1e-9);
  EXPECT_NEAR(lo.z(), -0.025, 1e-9);
  // Two puzzle cubes 1 mm apart: their facing faces disappear.
  CloudN::Ptr two = modelCloud(
      {box(0.049, 0.049, 0.049), box(0.049, 0.049, 0.049, {0.05, 0, 0, 0, 0, 0})}, 0.002);
  for (const auto& p : *two) EXPECT_FALSE(p.x > 0.02 && p.x < 0.03 && std::abs(p.normal_x) > 0.5);
}

TEST(Model, Symmetries) {
  EXPECT_EQ(findSymmetries({box(0.05, 0.05, 0.05)}).discrete.size(), 23u);
  EXPECT_EQ(findSymmetries({box(0.05, 0.05, 0.1)}).discrete.size(), 7u);
  const Symmetries cyl = findSymmetries({cylinder(0.025, 0.1)});
  EXPECT_NEAR(std::abs(cyl.continuous_axis.z()), 1.0, 1e-9);
  std::vector<Shape> handle{cylinder(0.01, 0.25, {0, 0, 0, 0, M_PI / 2, 0}),
                            box(0.05, 0.05, 0.05, {-0.15, 0, 0, 0, 0, 0}),
                            box(0.05, 0.05, 0.05, {0.15, 0, 0, 0, 0, 0})};
  const Symmetries h = findSymmetries(handle);
  EXPECT_EQ(h.discrete.size(), 7u);
  EXPECT_EQ(h.continuous_axis.norm(), 0.0);
  std::vector<Shape> part4{box(0.049, 0.049, 0.049),
                           box(0.049, 0.049, 0.049, {0.05, 0, 0, 0, 0, 0}),
                           box(0.049, 0.049, 0.049, {0.1, 0, 0, 0, 0, 0}),
                           box(0.049, 0.049, 0.049, {0.1, 0, 0.05, 0, 0, 0})};
  EXPECT_EQ(findSymmetries(part4).discrete.size(), 0u);
}

class Alignment : public ::testing::TestWithParam<int> {};

TEST_P(Alignment, NoisyPartialViewToKnownPose) {
  const int which = GetParam();
  std::vector<Shape> shapes;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (which == 0) {
    shapes = {box(0.05, 0.05, 0.05)};
    T = poseFromXyzRpy({0.45, 0.3, 0.025, 0, 0, 0.3});
  } else {
    shapes = {cylinder(0.025, 0.1)};
    T = poseFromXyzRpy({0.5, -0.25, 0.05, 0, 0, 0.0});
  }
  const Eigen::Vector3d viewpoint = T.translation() + Eigen::Vector3d(-0.12, 0.05, 0.3);
  const unsigned seed = 7 + which;
  CloudRGB scene = view(shapes, T, viewpoint, 0.001, seed);
  // Some table clutter of another cluster far away does not matter.
  LocateParams params;
  params.seed = seed;
  CloudRGB::Ptr scene_vox = voxelize(scene, params.leaf);
  ObjectSpec obj;
  obj.name = which == 0 ? "cube" : "cylinder";
  obj.shapes = shapes;
  const LocateResult r = locateObject(*scene_vox, obj, viewpoint, params);
  ASSERT_EQ(r.status, LocateResult::FOUND) << r.message << " (seed " << seed << ")";
  const double pos_mm = (r.pose.translation() - T.translation()).norm() * 1000;
  const double ang = angleModulo(T.linear(), r.pose.linear(), findSymmetries(shapes));
  EXPECT_LT(pos_mm, 2.0) << "seed " << seed;
  EXPECT_LT(ang, 2.0) << "seed " << seed;
  EXPECT_GT(r.inlier_ratio, 0.8);
  // the cluster's centroid: on the seen side of the object, within its size
  EXPECT_EQ(r.candidates, 1);
  EXPECT_LT((r.cluster_centre - T.translation()).norm(), 0.05);
}

INSTANTIATE_TEST_SUITE_P(CubeAndCylinder, Alignment, ::testing::Values(0, 1));

// A handle seen by the scene cameras through heavy depth noise (1 cm per point along the
// rays; task2_v3_3's scene views are that bad): the points' normals are mostly noise, so asking
// them to agree with the model's would leave many points unexplained; those too curved to tell
// count by their distance. The pose is the same either way (the ranking keeps the normals).
TEST(Alignment, NoisyViewIsExplainedWhereNormalsCannotTell) {
  std::vector<Shape> handle{cylinder(0.0125, 0.295, {0, 0, 0, 0, M_PI / 2, 0}),
                            box(0.055, 0.055, 0.055, {-0.175, 0, 0, 0, 0, 0}),
                            box(0.055, 0.055, 0.055, {0.175, 0, 0, 0, 0, 0})};
  const Eigen::Isometry3d T = poseFromXyzRpy({0.25, -0.38, 0.0275, 0, 0, 0.15});
  const Eigen::Vector3d viewpoint(1.13, 0.02, 1.29);
  LocateParams params = defaultLocateParams(false);
  params.decision_threshold = 0.014;  // as the node sets it from such a view's table
  CloudRGB::Ptr cloud = voxelize(view(handle, T, viewpoint, 0.01, 5), params.leaf);
  ObjectSpec obj;
  obj.name = "handle";
  obj.shapes = handle;
  const LocateResult r = locateObject(*cloud, obj, viewpoint, params);
  ASSERT_EQ(r.status, LocateResult::FOUND) << r.message;
  EXPECT_GT(r.inlier_ratio, 0.8);
  EXPECT_LT((r.pose.translation() - T.translation()).norm(), 0.01);
  LocateParams strict = params;
  strict.unreliable_normal_curvature = 1.0;  // every normal must agree
  const LocateResult s = locateObject(*cloud, obj, viewpoint, strict);
  EXPECT_LT(s.inlier_ratio, r.inlier_ratio - 0.1);
  EXPECT_LT((s.pose.translation() - r.pose.translation()).norm(), 1e-6);
}

// A handle seen from close range with one end out of the view (the TCP camera 0.3 m above
// it sees about 30 cm): the partial cluster still gives the pose (axis seeds).
TEST(Alignment, HandleWithOneEndOutOfView) {
  std::vector<Shape> handle{cylinder(0.01, 0.27, {0, 0, 0, 0, M_PI / 2, 0}),
                            box(0.05, 0.05, 0.05, {-0.16, 0, 0, 0, 0, 0}),
                            box(0.05, 0.05, 0.05, {0.16, 0, 0, 0, 0, 0})};
  for (const double yaw : {0.4, -1.2}) {
    const Eigen::Isometry3d T = poseFromXyzRpy({0.45, -0.5, 0.025, 0, 0, yaw});
    const Eigen::Vector3d axis = T.linear() * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d viewpoint = T.translation() - 0.06 * axis + Eigen::Vector3d(0, 0, 0.33);
    CloudRGB full = view(handle, T, viewpoint, 0.001, 11);
    CloudRGB cut;  // the part with x_obj < 0.105 (the +x cube is out of view)
    for (const auto& p : full)
      if (axis.dot(Eigen::Vector3d(p.x, p.y, p.z) - T.translation()) < 0.105) cut.push_back(p);
    LocateParams params = defaultLocateParams(true);
    ObjectSpec obj;
    obj.name = "handle";
    obj.shapes = handle;
    const LocateResult r = locateObject(*voxelize(cut, params.leaf), obj, viewpoint, params);
    ASSERT_EQ(r.status, LocateResult::FOUND) << r.message << " (yaw " << yaw << ")";
    EXPECT_LT((r.pose.translation() - T.translation()).norm() * 1000, 2.0) << "yaw " << yaw;
    EXPECT_LT(angleModulo(T.linear(), r.pose.linear(), findSymmetries(handle)), 2.0);
  }
}

// A cloud the vision benchmark dumped (--dump), as test/data keeps it: "# viewpoint x y z",
// "# pose (...) m00 ... m23" (the truth in the cloud's frame), then "x y z" per point.
struct Recorded {
  CloudRGB cloud;
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  Eigen::Vector4d support = Eigen::Vector4d::Zero();  // "# support a b c d", if recorded
};

Recorded loadRecorded(const std::string& name) {
  Recorded rec;
  std::ifstream in(std::string(EUROC_VISION_TEST_DATA) + "/" + name);
  EXPECT_TRUE(in.good()) << name;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream is(line);
    if (line.rfind("# viewpoint", 0) == 0) {
      std::string a, b;
      is >> a >> b >> rec.viewpoint.x() >> rec.viewpoint.y() >> rec.viewpoint.z();
    } else if (line.rfind("# pose", 0) == 0) {
      std::string word;
      while (is >> word && word.back() != ')') {
      }
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 4; ++j) is >> rec.truth.matrix()(i, j);
    } else if (line.rfind("# support", 0) == 0) {
      std::string word;
      while (is >> word && word.back() != ')') {
      }
      for (int i = 0; i < 4; ++i) is >> rec.support(i);
    } else if (!line.empty() && line[0] != '#') {
      PointRGB p;
      is >> p.x >> p.y >> p.z;
      p.r = 255;
      p.g = p.b = 0;
      rec.cloud.push_back(p);
    }
  }
  return rec;
}

// Recorded close-range views (bench dumps) where the far cube of a handle lies outside the
// image: the estimate failed (inlier ratio 0.53 / 0.34) before the axis seeds.
// Parameter: the file and the handle's bar length (the cubes of 5 cm sit at its ends).
using RecordedView = std::pair<std::string, double>;
class RecordedHandle : public ::testing::TestWithParam<RecordedView> {};

TEST_P(RecordedHandle, FoundWithinTwoMillimetres) {
  const Recorded rec = loadRecorded(GetParam().first);
  ASSERT_GT(rec.cloud.size(), 1000u);
  const double bar = GetParam().second, end = bar / 2 + 0.025;
  std::vector<Shape> handle{cylinder(0.01, bar, {0, 0, 0, 0, M_PI / 2, 0}),
                            box(0.05, 0.05, 0.05, {-end, 0, 0, 0, 0, 0}),
                            box(0.05, 0.05, 0.05, {end, 0, 0, 0, 0, 0})};
  ObjectSpec obj;
  obj.name = "handle";
  obj.shapes = handle;
  const LocateResult r = locateObject(rec.cloud, obj, rec.viewpoint, defaultLocateParams(true));
  ASSERT_EQ(r.status, LocateResult::FOUND) << r.message;
  EXPECT_LT((r.pose.translation() - rec.truth.translation()).norm() * 1000, 2.0);
  EXPECT_LT(angleModulo(rec.truth.linear(), r.pose.linear(), findSymmetries(handle)), 2.0);
  EXPECT_GT(r.inlier_ratio, 0.9);
}

INSTANTIATE_TEST_SUITE_P(FarEndOutOfView, RecordedHandle,
                         ::testing::Values(RecordedView{"task1_v1_tcp_blue_handle.xyz", 0.25},
                                           RecordedView{"task4_v2_1_tcp_green_handle.xyz", 0.27}),
                         [](const ::testing::TestParamInfo<RecordedView>& info) {
                           return info.param.first.substr(0, info.param.first.find("_tcp"));
                         });

// Cubes seen from straight above at close range (bench dumps, TCP views with 4 mm depth
// noise per frame): only their top faces, so the yaw rests on the face's outline.
// task4_v1_3: the coarse ICP against the 5 mm feature model turned it from the footprint's
// 85 deg to 89.8, where that model's lattice lines up with the world-aligned voxels of the
// cloud (5.2 deg off the truth). task2_v3_1: the 3D ICP against the 1 mm model left it at
// 0.3 deg, the truth 5.24 (its inlier ratio the same at both): the outline across the line
// of sight (refineOutline) tells them apart. Parameter: the file and the decision distance
// the node set from that view's table (0: none recorded), the cube's edge.
using RecordedCube = std::tuple<std::string, double, double>;
class RecordedCubeFromAbove : public ::testing::TestWithParam<RecordedCube> {};

TEST_P(RecordedCubeFromAbove, KeepsItsYaw) {
  const auto& [file, decision, edge] = GetParam();
  const Recorded rec = loadRecorded(file);
  ASSERT_GT(rec.cloud.size(), 500u);
  const std::vector<Shape> cube{box(edge, edge, edge)};
  ObjectSpec obj;
  obj.name = "cube";
  obj.shapes = cube;
  LocateParams params = defaultLocateParams(true);
  if (decision > 0.0) params.decision_threshold = decision;
  const LocateResult r = locateObject(rec.cloud, obj, rec.viewpoint, params);
  ASSERT_EQ(r.status, LocateResult::FOUND) << r.message;
  EXPECT_LT((r.pose.translation() - rec.truth.translation()).norm() * 1000, 2.0);
  EXPECT_LT(angleModulo(rec.truth.linear(), r.pose.linear(), findSymmetries(cube)), 1.5);
}

INSTANTIATE_TEST_SUITE_P(
    Alignment, RecordedCubeFromAbove,
    ::testing::Values(RecordedCube{"task4_v1_3_tcp_yellow_cube.xyz", 0.00305, 0.05},
                      RecordedCube{"task2_v3_1_tcp_green_cube.xyz", 0.0, 0.045}));

// Cubes from straight above through heavy depth noise (the _3 scenes of task 2, calibration
// errors 2.4 times the typical ones; their dumped TCP views noised once more, 1 mm along the
// rays): the dense ICP tilted them 2.5 deg and left the yaw 9.5 / 7.6 deg off (relative to
// the TCP). The table plane the view saw sets them upright (the tilt is the table's, seen by
// the same camera), and the outline along its normal finds the yaw. Parameter: the file and
// the decision distance the node set from that view's table, the cube's edge.
using RecordedNoisy = std::tuple<std::string, double, double>;
class RecordedNoisyCube : public ::testing::TestWithParam<RecordedNoisy> {};

TEST_P(RecordedNoisyCube, SetUprightOnTheTable) {
  const auto& [file, decision, edge] = GetParam();
  const Recorded rec = loadRecorded(file);
  ASSERT_GT(rec.cloud.size(), 500u);
  ASSERT_GT(rec.support.head<3>().norm(), 0.5) << "no support plane recorded";
  const std::vector<Shape> cube{box(edge, edge, edge)};
  ObjectSpec obj;
  obj.name = "cube";
  obj.shapes = cube;
  LocateParams params = defaultLocateParams(true);
  params.decision_threshold = decision;
  params.support_normal = rec.support.head<3>();
  params.support_offset = rec.support.w();
  const LocateResult r = locateObject(rec.cloud, obj, rec.viewpoint, params);
  ASSERT_EQ(r.status, LocateResult::FOUND) << r.message;
  EXPECT_TRUE(r.rested);
  // Upright: one of the cube's axes along the plane's normal.
  const Eigen::Vector3d up = r.pose.linear().transpose() * rec.support.head<3>().normalized();
  EXPECT_GT(up.cwiseAbs().maxCoeff(), std::cos(1e-4));
  EXPECT_LT((r.pose.translation() - rec.truth.translation()).norm() * 1000, 3.0);
  EXPECT_LT(angleModulo(rec.truth.linear(), r.pose.linear(), findSymmetries(cube)), 1.5);
}

INSTANTIATE_TEST_SUITE_P(
    Alignment, RecordedNoisyCube,
    ::testing::Values(RecordedNoisy{"task2_v3_3_tcp_green_cube_noisy.xyz", 0.00535, 0.045},
                      RecordedNoisy{"task2_v1_3_tcp_red_cube_noisy.xyz", 0.00533, 0.05}));

TEST(Model, RestDirections) {
  const RestDirections b = restDirections({box(0.05, 0.03, 0.02)});
  EXPECT_EQ(b.fixed.size(), 6u);
  EXPECT_TRUE(b.across.empty());
  const RestDirections c = restDirections({cylinder(0.02, 0.1, {0, 0, 0, 0, M_PI / 2, 0})});
  ASSERT_EQ(c.fixed.size(), 2u);
  ASSERT_EQ(c.across.size(), 1u);
  EXPECT_GT(std::abs(c.across[0].x()), 1.0 - 1e-9);  // the axis, along the object's x
  // Lying down, rolled about its axis and tilted 3 deg: the nearest rest direction is the
  // radial one under the tilt, 3 deg away.
  const Eigen::Vector3d up =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()) *
      (Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitZ());
  Eigen::Vector3d nearest;
  EXPECT_NEAR(nearestRestDirection(c, up, &nearest) * 180 / M_PI, 3.0, 1e-6);
  EXPECT_NEAR(nearest.x(), 0.0, 1e-9);
  Eigen::Vector3d none;
  EXPECT_FALSE(std::isfinite(nearestRestDirection(RestDirections{}, up, &none)));
}

// The support plane sets upright only what rests on it: a cube lying on a 5 cm block and one
// leaning 20 deg keep the free fit; a cylinder lying on the table is set on its side.
TEST(Alignment, SetUprightOnlyWhatRestsOnTheTable) {
  struct Case {
    std::vector<Shape> shapes;
    std::array<double, 6> pose;
    bool rests;
    std::string why;  // the start of rest_note when it does not
  };
  const std::vector<Case> cases{
      {{box(0.05, 0.05, 0.05)}, {0.4, 0.2, 0.025, 0, 0, 0.3}, true, ""},
      {{box(0.05, 0.05, 0.05)}, {0.4, 0.2, 0.075, 0, 0, 0.3}, false, "lowest point"},
      {{box(0.05, 0.05, 0.05)}, {0.4, 0.2, 0.04, 0.35, 0, 0.3}, false, "tilted"},
      {{cylinder(0.02, 0.1)}, {0.4, 0.2, 0.02, M_PI / 2, 0, 0.5}, true, ""}};
  for (size_t k = 0; k < cases.size(); ++k) {
    const Eigen::Isometry3d T = poseFromXyzRpy(cases[k].pose);
    const Eigen::Vector3d viewpoint = T.translation() + Eigen::Vector3d(0.03, -0.02, 0.3);
    LocateParams params = defaultLocateParams(true);
    params.support_normal = Eigen::Vector3d::UnitZ();
    params.support_offset = 0.0;
    ObjectSpec obj;
    obj.name = "object";
    obj.shapes = cases[k].shapes;
    const CloudRGB::Ptr cloud =
        voxelize(view(cases[k].shapes, T, viewpoint, 0.001, 3 + k), params.leaf);
    const LocateResult r = locateObject(*cloud, obj, viewpoint, params);
    ASSERT_EQ(r.status, LocateResult::FOUND) << r.message << " (case " << k << ")";
    EXPECT_EQ(r.rested, cases[k].rests) << "case " << k << ": " << r.rest_note;
    if (cases[k].why.empty())
      EXPECT_EQ(r.rest_note, "") << "case " << k;  // rested: nothing to explain
    else
      EXPECT_EQ(r.rest_note.rfind(cases[k].why, 0), 0u) << "case " << k << ": " << r.rest_note;
    EXPECT_LT((r.pose.translation() - T.translation()).norm() * 1000, 2.0) << "case " << k;
    EXPECT_LT(angleModulo(T.linear(), r.pose.linear(), findSymmetries(cases[k].shapes)), 2.0)
        << "case " << k;
  }
}

// A stepped puzzle part seen from straight above shows only its tops, 5 cm apart in height:
// separate clusters, merged because together they still fit the part's size.
TEST(Alignment, SteppedPartSeenFromAboveInTwoClusters) {
  const double e = 0.049;
  std::vector<Shape> part{box(e, e, e, {0, 0.05, 0, 0, 0, 0}),
                          box(e, e, e, {0.05, 0.05, 0, 0, 0, 0}), box(e, e, e, {0, 0, 0, 0, 0, 0}),
                          box(e, e, e, {0, 0.05, 0.05, 0, 0, 0}),
                          box(e, e, e, {0, 0, 0.05, 0, 0, 0})};
  const Eigen::Isometry3d T = poseFromXyzRpy({-0.05, 0.55, 0.0245, 0, 0, -0.3});
  const Eigen::Vector3d viewpoint = T * Eigen::Vector3d(0.0, 0.045, 0.36);
  LocateParams params = defaultLocateParams(true);
  CloudRGB::Ptr cloud = voxelize(view(part, T, viewpoint, 0.001, 5), params.leaf);
  ASSERT_GE(euclideanClusters(*cloud, params.cluster_tolerance, params.min_cluster_points).size(),
            2u);
  ObjectSpec obj;
  obj.name = "puzzle_part_5";
  obj.shapes = part;
  const LocateResult r = locateObject(*cloud, obj, viewpoint, params);
  ASSERT_EQ(r.status, LocateResult::FOUND) << r.message;
  // Tops only: x, y and yaw rest on the squares' edges.
  EXPECT_LT((r.pose.translation() - T.translation()).norm() * 1000, 3.0);
  EXPECT_LT(angleModulo(T.linear(), r.pose.linear(), findSymmetries(part)), 3.0);
}

// A view whose camera pose is believed 3 cm / 1 degree off: the table (z = 0) and a robot
// link seen in it give the correction back; with the table alone only z, roll and pitch.
TEST(ViewCorrection, TableAndRobotGiveTheCameraError) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Primitive link;
  link.type = Shape::BOX;
  link.size = Eigen::Vector3d(0.12, 0.12, 0.5);
  link.pose.translation() = Eigen::Vector3d(0.0, -0.8, 0.25);
  Primitive upper = link;
  upper.type = Shape::CYLINDER;
  upper.radius = 0.06;
  upper.length = 0.4;
  upper.pose = Eigen::Translation3d(0.15, -0.8, 0.55) *
               Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY());
  std::vector<Eigen::Vector3d> truth;
  for (int i = 0; i < 6000; ++i) truth.emplace_back(0.9 * u(rng), 0.9 * u(rng), noise(rng));
  // Points on the link's faces that a camera at (0.8, 0, 1.2) sees (x+, y+, top) and on the
  // cylinder's upper half.
  for (int i = 0; i < 1500; ++i) {
    const double a = 0.06 * u(rng), b = 0.06 * u(rng), c = 0.25 * u(rng);
    truth.push_back(link.pose * Eigen::Vector3d(0.06 + noise(rng), a, c));
    truth.push_back(link.pose * Eigen::Vector3d(a, 0.06 + noise(rng), c));
    truth.push_back(link.pose * Eigen::Vector3d(a, b, 0.25 + noise(rng)));
    const double phi = M_PI / 2 * u(rng) - M_PI / 2;  // the side facing up (+x local is down)
    truth.push_back(upper.pose * Eigen::Vector3d((0.06 + noise(rng)) * std::cos(phi),
                                                 (0.06 + noise(rng)) * std::sin(phi),
                                                 0.2 * u(rng)));
  }
  const Eigen::Isometry3d E = Eigen::Translation3d(0.02, -0.015, 0.012) *
                              Eigen::AngleAxisd(0.012, Eigen::Vector3d(0.3, -0.5, 1).normalized());
  const CloudRGB seen = believedView(truth, E);
  ViewCorrectionParams params;
  const ViewCorrection vc =
      fitViewCorrection(seen, {link, upper}, 2.0, 2.0, Eigen::Isometry3d::Identity(), params);
  ASSERT_TRUE(vc.ok) << vc.why;
  EXPECT_GT(vc.robot_points, 1000);
  const Eigen::Isometry3d D = vc.correction * E.inverse();  // identity when exact
  EXPECT_LT(D.translation().norm(), 0.003);
  EXPECT_LT(Eigen::AngleAxisd(D.linear()).angle(), 0.002);
  EXPECT_LT(vc.robot_rms_after, vc.robot_rms_before);
  // Without the robot: the table fixes z, roll and pitch; x, y and yaw stay at the prior.
  const ViewCorrection table_only =
      fitViewCorrection(seen, {}, 2.0, 2.0, Eigen::Isometry3d::Identity(), params);
  ASSERT_TRUE(table_only.ok);
  const Eigen::Isometry3d Dt = table_only.correction * E.inverse();
  EXPECT_LT(std::abs(Dt.translation().z()), 0.003);
  EXPECT_LT(std::abs((Dt.linear() * Eigen::Vector3d::UnitZ()).head<2>().norm()), 0.003);
  EXPECT_LT(table_only.correction.translation().head<2>().norm(), 0.005);
}

// The arm standing straight up at the world origin is a body of revolution about the
// vertical through it: seen from the mast, it leaves the turn about that vertical at the
// prior. With the forearm leaned out across the line of sight (the scan's calibration
// look), the turn moves the forearm along the line of sight and the fit finds it.
TEST(ViewCorrection, ALeanedForearmShowsTheTurnAboutTheArmBase) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Vector3d cam(1.2, 0.0, 1.25);  // the mast's head (euroc_sim's base.yml)
  auto cylinder = [](const Eigen::Vector3d& from, const Eigen::Vector3d& to, double radius) {
    Primitive c;
    c.type = Shape::CYLINDER;
    c.radius = radius;
    c.length = (to - from).norm();
    c.pose = Eigen::Translation3d((from + to) / 2) *
             Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), to - from);
    return c;
  };
  const Eigen::Vector3d elbow(0.0, 0.0, 0.71);
  const Primitive upper = cylinder(Eigen::Vector3d::Zero(), elbow, 0.07);
  const Primitive upright = cylinder(elbow, elbow + Eigen::Vector3d(0, 0, 0.45), 0.06);
  const Primitive leaned =
      cylinder(elbow, elbow + 0.45 * Eigen::Vector3d(0, std::sin(1.0), std::cos(1.0)), 0.06);
  // The side of a cylinder that the camera sees, and the table top.
  auto visible = [&](const Primitive& c, int n, std::vector<Eigen::Vector3d>* out) {
    for (int i = 0; i < n; ++i) {
      const double phi = 2 * M_PI * u(rng), h = (u(rng) - 0.5) * c.length;
      const Eigen::Vector3d nl(std::cos(phi), std::sin(phi), 0.0);
      const Eigen::Vector3d p = c.pose * (c.radius * nl + Eigen::Vector3d(0, 0, h));
      if ((c.pose.linear() * nl).dot(cam - p) <= 0) continue;
      out->push_back(p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
  };
  const Eigen::Isometry3d E = Eigen::Translation3d(0.01, -0.02, 0.008) *
                              Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(0.004, Eigen::Vector3d::UnitX());
  auto fittedYaw = [&](const Primitive& forearm, double* rms) {
    std::vector<Eigen::Vector3d> truth;
    for (int i = 0; i < 6000; ++i)
      truth.emplace_back(1.8 * u(rng) - 0.9, 1.8 * u(rng) - 0.9, noise(rng));
    visible(upper, 6000, &truth);
    visible(forearm, 4000, &truth);
    const CloudRGB seen = believedView(truth, E);
    const ViewCorrection vc = fitViewCorrection(
        seen, {upper, forearm}, 2.0, 2.0, Eigen::Isometry3d::Identity(), ViewCorrectionParams());
    EXPECT_TRUE(vc.ok) << vc.why;
    *rms = vc.robot_rms_after;
    const Eigen::Matrix3d R = vc.correction.linear();
    return std::atan2(R(1, 0), R(0, 0)) * 180 / M_PI;
  };
  double rms_upright, rms_leaned;
  const double yaw_upright = fittedYaw(upright, &rms_upright);
  const double yaw_leaned = fittedYaw(leaned, &rms_leaned);
  EXPECT_LT(std::abs(yaw_upright), 0.05);  // left at the prior (identity)
  EXPECT_NEAR(yaw_leaned, 0.5, 0.05);
  EXPECT_LT(rms_leaned, 0.0025);
}

TEST(Locate, StatusWithoutAPose) {
  ObjectSpec obj;
  obj.name = "cube";
  obj.shapes = {box(0.05, 0.05, 0.05)};
  LocateParams params;
  EXPECT_EQ(locateObject(CloudRGB(), obj, Eigen::Vector3d::Zero(), params).status,
            LocateResult::NOT_FOUND);
  // A 30 cm long bar of the colour is no 5 cm cube.
  CloudRGB bar;
  for (int i = 0; i < 300; ++i) {
    PointRGB p;
    p.x = i * 0.001f;
    p.y = p.z = 0.0f;
    bar.push_back(p);
  }
  const LocateResult r = locateObject(bar, obj, Eigen::Vector3d(0, 0, 1), params);
  EXPECT_EQ(r.status, LocateResult::NOT_FOUND);
  EXPECT_NE(r.message.find("none of the size"), std::string::npos);
  EXPECT_EQ(r.candidates, 0);
  // A cluster of the cube's size that is no cube (a flat 5 x 5 cm square seen edge-on,
  // its points spread 2 cm deep) is not found, but its centroid says where to look closer.
  CloudRGB blob;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      PointRGB p;
      p.x = 0.4f + 0.0025f * i;
      p.y = 0.1f + 0.0025f * j;
      p.z = 0.02f * static_cast<float>((i * 7 + j * 13) % 11) / 10.0f;
      blob.push_back(p);
    }
  const LocateResult b = locateObject(blob, obj, Eigen::Vector3d(0.45, 0.1, 1.0), params);
  EXPECT_NE(b.status, LocateResult::FOUND);
  EXPECT_EQ(b.candidates, 1);
  EXPECT_NEAR(b.cluster_centre.x(), 0.42375, 1e-4);
  EXPECT_NEAR(b.cluster_centre.y(), 0.12375, 1e-4);
}

TEST(Filters, RobotPrimitivesAndTable) {
  Primitive link;
  link.type = Shape::CYLINDER;
  link.radius = 0.05;
  link.length = 0.2;
  link.pose.translation() = Eigen::Vector3d(0, 0, 0.5);
  EXPECT_TRUE(insidePrimitive(link, Eigen::Vector3d(0.06, 0, 0.5), 0.02));
  EXPECT_FALSE(insidePrimitive(link, Eigen::Vector3d(0.08, 0, 0.5), 0.02));
  CloudRGB c;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.002);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  for (int i = 0; i < 2000; ++i) {
    PointRGB p;
    p.x = u(rng);
    p.y = u(rng);
    p.z = n(rng);
    c.push_back(p);
  }
  PointRGB top;
  top.x = 0.3;
  top.y = 0.1;
  top.z = 0.05;
  c.push_back(top);
  PointRGB on_link;
  on_link.x = 0.0;
  on_link.y = 0.0;
  on_link.z = 0.45;
  c.push_back(on_link);
  CloudRGB::Ptr free = removeInside(c, {link}, 0.02);
  EXPECT_EQ(free->size(), c.size() - 1);
  const TablePlane plane = fitTablePlane(*free, 2.0, 2.0, 0.05, 0.004, 100, 0.06);
  EXPECT_TRUE(plane.fitted);
  CloudRGB above, table;
  splitTable(*free, plane, 0.01, 2.0, 2.0, &above, &table);
  ASSERT_EQ(above.size(), 1u);
  EXPECT_FLOAT_EQ(above[0].z, 0.05f);
}

TEST(Filters, PlaneNoiseIsTheSpreadTheObjectCloudHas) {
  // A tilted table with 3 mm of depth noise and a tenth of its points an object's foot
  // 4-6 mm above it. On a 1 cm grid each 3 mm voxel holds one point: the noise comes back
  // (robustly). On a 0.5 mm grid the voxels split the noise into slabs, whose centroids
  // spread about as much as a voxelized object top with the same noise: what locate's
  // inlier distance has to allow for.
  TablePlane plane;
  plane.coefficients = Eigen::Vector4d(0.02, -0.01, 1.0, -0.01);
  plane.coefficients /= plane.coefficients.head<3>().norm();
  plane.fitted = true;
  const Eigen::Vector4d& c = plane.coefficients;
  const auto table = [&c](double spacing, unsigned seed) {
    CloudRGB t;
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.003);
    std::uniform_real_distribution<double> foot(0.004, 0.006);
    int i = 0;
    for (double x = -0.3; x < 0.3; x += spacing)
      for (double y = -0.3; y < 0.3; y += spacing, ++i) {
        const double above = i % 10 == 0 ? foot(rng) : noise(rng);
        PointRGB p;
        // on the plane at (x, y), moved along its normal
        const double z = -(c.w() + c.x() * x + c.y() * y) / c.z();
        p.x = static_cast<float>(x + above * c.x());
        p.y = static_cast<float>(y + above * c.y());
        p.z = static_cast<float>(z + above * c.z());
        t.push_back(p);
      }
    return t;
  };
  EXPECT_NEAR(planeNoise(table(0.01, 1), plane, 0.003, 50), 0.003, 0.0006);
  CloudRGB top;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.003);
  for (double x = 0.0; x < 0.05; x += 0.0005)
    for (double y = 0.0; y < 0.05; y += 0.0005) {
      PointRGB p;
      p.x = static_cast<float>(x);
      p.y = static_cast<float>(y);
      p.z = static_cast<float>(0.05 + noise(rng));
      top.push_back(p);
    }
  std::vector<double> dz;
  for (const auto& p : *voxelize(top, 0.003)) dz.push_back(std::abs(p.z - 0.05));
  std::nth_element(dz.begin(), dz.begin() + dz.size() / 2, dz.end());
  const double top_spread = 1.4826 * dz[dz.size() / 2];
  const double fine = planeNoise(table(0.0005, 2), plane, 0.003, 50);
  EXPECT_NEAR(fine, top_spread, 0.2 * top_spread);
  EXPECT_GT(fine, 0.003);  // slabs: wider than the raw noise, not narrower
  EXPECT_EQ(planeNoise(CloudRGB(), plane, 0.003, 50), 0.0);  // no table in view
}

TEST(Filters, BoundingRadiusHoldsThePrimitive) {
  // Every surface point of a box, cylinder and sphere lies within the radius, and one
  // corner (or rim point) lies on it.
  Primitive box;
  box.type = Shape::BOX;
  box.size = Eigen::Vector3d(0.1, 0.2, 0.3);
  EXPECT_NEAR(boundingRadius(box), Eigen::Vector3d(0.05, 0.1, 0.15).norm(), 1e-12);
  Primitive cyl;
  cyl.type = Shape::CYLINDER;
  cyl.radius = 0.03;
  cyl.length = 0.08;
  EXPECT_NEAR(boundingRadius(cyl), 0.05, 1e-12);
  Primitive ball;
  ball.type = Shape::SPHERE;
  ball.radius = 0.04;
  EXPECT_EQ(boundingRadius(ball), 0.04);
  for (const Primitive* p : {&box, &cyl, &ball})
    EXPECT_FALSE(insidePrimitive(*p, Eigen::Vector3d(boundingRadius(*p) + 1e-6, 0, 0), 0.0));
}

TEST(Filters, HeldColourNearTheGripperIsRemoved) {
  ColorClass blue;
  blue.hex = "0000ff";
  blue.hue = 240.0;
  CloudRGB c;
  auto add = [&c](double x, uint8_t r, uint8_t g, uint8_t b) {
    PointRGB p;
    p.x = static_cast<float>(x);
    p.y = 0.0f;
    p.z = 0.1f;
    p.r = r;
    p.g = g;
    p.b = b;
    c.push_back(p);
  };
  add(0.05, 0, 0, 255);  // the held object, near the gripper: removed
  add(0.05, 255, 0, 0);  // another colour near the gripper: kept
  add(0.50, 0, 0, 255);  // the same colour far away: kept
  CloudRGB::Ptr out = removeColourNear(c, blue, Eigen::Vector3d(0, 0, 0.1), 0.2);
  ASSERT_EQ(out->size(), 2u);
  EXPECT_EQ((*out)[0].r, 255);
  EXPECT_FLOAT_EQ((*out)[1].x, 0.5f);
}

// new_obstacle fault: a post put up after the scan, where ten views had seen free space,
// is occupied after the first view of it, and stays so after a ray that passes its cell.
TEST(Map, OneViewOfANewObstacleWhereViewsSawFreeSpaceMarksItOccupied) {
  OccupancyMap map{MapConfig{}};
  const Eigen::Vector3d origin(0.0, 0.0, 1.0);
  std::vector<Eigen::Vector3d> table, post, none;
  for (double x = 0.25; x < 0.45; x += 0.005)
    for (double y = 0.25; y < 0.45; y += 0.005) table.emplace_back(x, y, 0.0);
  for (double x = 0.33; x < 0.37; x += 0.005)
    for (double y = 0.33; y < 0.37; y += 0.005) post.emplace_back(x, y, 0.205);
  for (int i = 0; i < 10; ++i) map.insert(none, table, origin);
  const Eigen::Vector3d top(0.355, 0.355, 0.205);
  ASSERT_EQ(map.cellAt(top), OccupancyMap::FREE);
  map.insert(post, table, origin);
  EXPECT_EQ(map.cellAt(top), OccupancyMap::OCCUPIED);
  // a ray from elsewhere through that cell alone (no hit of its own near it)
  const std::vector<Eigen::Vector3d> beyond{top + (top - Eigen::Vector3d(1.0, 1.0, 0.5)) * 0.5};
  map.insert(none, beyond, Eigen::Vector3d(1.0, 1.0, 0.5));
  EXPECT_EQ(map.cellAt(top), OccupancyMap::OCCUPIED);
}

TEST(Map, ProbabilitiesThatCannotMakeAMapAreNamed) {
  EXPECT_EQ(mapProbabilitiesProblem(MapConfig{}), "");
  MapConfig c;
  c.prob_hit = 0.4;
  EXPECT_NE(mapProbabilitiesProblem(c).find("prob_hit"), std::string::npos);
  c = MapConfig{};
  c.prob_miss = std::nan("");
  EXPECT_NE(mapProbabilitiesProblem(c).find("between 0 and 1"), std::string::npos);
  c = MapConfig{};
  c.clamp_min = 0.6;
  EXPECT_NE(mapProbabilitiesProblem(c).find("clamp_min"), std::string::npos);
}

TEST(Map, RaysClearHitsOccupyBoxClears) {
  MapConfig cfg;
  cfg.resolution = 0.01;
  OccupancyMap map(cfg);
  // Never observed: unknown; below the table: occupied.
  EXPECT_EQ(map.cellAt({0.2, 0.2, 0.3}), OccupancyMap::UNKNOWN);
  EXPECT_EQ(map.cellAt({0.2, 0.2, -0.02}), OccupancyMap::OCCUPIED);
  const Eigen::Vector3d origin(0.0, 0.0, 1.0);
  std::vector<Eigen::Vector3d> hits, table;
  for (double x = 0.3; x < 0.36; x += 0.005)
    for (double y = 0.3; y < 0.36; y += 0.005) hits.emplace_back(x, y, 0.055);
  for (double x = -0.2; x < 0.2; x += 0.005) table.emplace_back(x, 0.005, 0.0);
  for (int i = 0; i < 3; ++i) map.insert(hits, table, origin);
  EXPECT_EQ(map.cellAt({0.325, 0.325, 0.055}), OccupancyMap::OCCUPIED);
  EXPECT_EQ(map.cellAt({0.16, 0.16, 0.5}), OccupancyMap::FREE);           // on a ray to the box
  EXPECT_EQ(map.cellAt({0.005, 0.005, 0.005}), OccupancyMap::FREE);       // just above the table
  EXPECT_EQ(map.cellAt({0.005, 0.005, -0.005}), OccupancyMap::OCCUPIED);  // the table itself
  EXPECT_EQ(map.cellAt({-0.5, 0.5, 0.5}), OccupancyMap::UNKNOWN);

  Eigen::Vector3d grid_origin;
  std::array<uint32_t, 3> dims;
  std::vector<uint8_t> data;
  map.toVoxelGrid(&grid_origin, &dims, &data);
  EXPECT_EQ(dims[0], 220u);
  EXPECT_EQ(dims[2], 155u);
  auto at = [&](double x, double y, double z) {
    const size_t ix = static_cast<size_t>((x - grid_origin.x()) / 0.01);
    const size_t iy = static_cast<size_t>((y - grid_origin.y()) / 0.01);
    const size_t iz = static_cast<size_t>((z - grid_origin.z()) / 0.01);
    return data[ix + dims[0] * (iy + dims[1] * iz)];
  };
  EXPECT_EQ(at(0.325, 0.325, 0.055), OccupancyMap::OCCUPIED);
  EXPECT_EQ(at(0.16, 0.16, 0.5), OccupancyMap::FREE);
  EXPECT_EQ(at(-0.5, 0.5, 0.5), OccupancyMap::UNKNOWN);
  EXPECT_EQ(at(0.5, -0.5, -0.03), OccupancyMap::OCCUPIED);

  Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
  box.translation() = Eigen::Vector3d(0.33, 0.33, 0.05);
  EXPECT_GT(map.clearBox(box, Eigen::Vector3d(0.1, 0.1, 0.1)), 0u);
  EXPECT_EQ(map.cellAt({0.325, 0.325, 0.055}), OccupancyMap::FREE);
  EXPECT_EQ(map.cellAt({0.325, 0.325, -0.005}), OccupancyMap::OCCUPIED);  // table kept
  EXPECT_FALSE(map.binaryData().empty());
  map.reset();
  EXPECT_EQ(map.cellAt({0.16, 0.16, 0.5}), OccupancyMap::UNKNOWN);
}

TEST(Map, AnObjectSetDownWhereTheMapSawFreeSpaceIsFilledAndStays) {
  MapConfig cfg;
  cfg.resolution = 0.01;
  OccupancyMap map(cfg);
  const Eigen::Vector3d origin(0.3, 0.3, 1.0);
  std::vector<Eigen::Vector3d> table, top;
  for (double x = 0.2; x < 0.4; x += 0.005)
    for (double y = 0.2; y < 0.4; y += 0.005) table.emplace_back(x, y, 0.0);
  for (int i = 0; i < 3; ++i) map.insert({}, table, origin);
  const Eigen::Vector3d inside(0.305, 0.305, 0.045);
  ASSERT_EQ(map.cellAt(inside), OccupancyMap::FREE);  // the zone, empty when scanned

  Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
  box.translation() = Eigen::Vector3d(0.3, 0.3, 0.05);
  const Eigen::Vector3d size(0.06, 0.06, 0.1);
  EXPECT_GT(map.fillBox(box, size), 0u);
  EXPECT_EQ(map.cellAt(inside), OccupancyMap::OCCUPIED);
  EXPECT_EQ(map.cellAt({0.305, 0.355, 0.045}), OccupancyMap::FREE);       // beside the box
  EXPECT_EQ(map.cellAt({0.305, 0.305, -0.005}), OccupancyMap::OCCUPIED);  // the table kept
  EXPECT_EQ(map.fillBox(box, size), 0u);                                  // already filled

  // views of its top, as a camera above sees the object: the inside stays occupied
  for (double x = 0.275; x < 0.33; x += 0.005)
    for (double y = 0.275; y < 0.33; y += 0.005) top.emplace_back(x, y, 0.1);
  for (int i = 0; i < 3; ++i) map.insert(top, {}, origin);
  EXPECT_EQ(map.cellAt(inside), OccupancyMap::OCCUPIED);
  // and clearing it (the object picked again) frees it
  EXPECT_GT(map.clearBox(box, size), 0u);
  EXPECT_EQ(map.cellAt(inside), OccupancyMap::FREE);
}

TEST(Cloud, ClipSegmentToABox) {
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(1, 1, 1));
  double a = 0, b = 0;
  // from outside, through, and out again
  ASSERT_TRUE(clipSegment({-2, 0, 0.5}, {2, 0, 0.5}, box, &a, &b));
  EXPECT_NEAR(a, 0.25, 1e-12);
  EXPECT_NEAR(b, 0.75, 1e-12);
  // from inside to a point inside: all of it
  ASSERT_TRUE(clipSegment({0, 0, 0.5}, {0.5, 0.5, 0.5}, box, &a, &b));
  EXPECT_EQ(a, 0.0);
  EXPECT_EQ(b, 1.0);
  // parallel to a face, outside it; and one that passes the box by
  EXPECT_FALSE(clipSegment({-2, 0, 1.5}, {2, 0, 1.5}, box, &a, &b));
  EXPECT_FALSE(clipSegment({-2, 0, 2}, {-1.5, 0, 0.5}, box, &a, &b));
}

TEST(Map, NoReturnRaysClearTheFarCellsOfTheirView) {
  // A depth camera on a cell boundary (y = 0.02) looking along -x, 22 deg down, no return
  // anywhere (nothing within max_range): the view's rays pass over the space behind a robot
  // 1.2-2 m away. Every cell of a band there, in the plane of the centre column, must come
  // out free. Rays to max_range every 4th pixel left that one-cell sheet unknown (the
  // control below); rays cut at the map's bounds, every pixel, do not.
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 554.0;
  k.cx = 319.5;
  k.cy = 239.5;
  DepthImage depth;
  depth.width = k.width;
  depth.height = k.height;
  depth.data.assign(static_cast<size_t>(k.width) * k.height,
                    std::numeric_limits<float>::quiet_NaN());
  const double t = 22.0 * M_PI / 180.0;
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, 1, 0);                        // right
  R.col(1) = Eigen::Vector3d(std::sin(t), 0, -std::cos(t));   // down
  R.col(2) = Eigen::Vector3d(-std::cos(t), 0, -std::sin(t));  // forward
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(1.15, 0.02, 1.31);
  MapConfig cfg;
  auto unknown_in_band = [&](const OccupancyMap& map) {
    int n = 0;
    for (double x = -0.795; x < -0.2; x += 0.01)
      for (double z = 0.555; z < 0.7; z += 0.01)
        n += map.cellAt({x, 0.025, z}) == OccupancyMap::UNKNOWN;
    return n;
  };
  OccupancyMap strided(cfg);
  strided.insert({}, missingRayEnds(depth, k, T, 3.5, 4), T.translation());
  EXPECT_GT(unknown_in_band(strided), 0) << "the control no longer shows the sheet";

  OccupancyMap cut(cfg);
  const Eigen::AlignedBox3d bounds(cfg.min, cfg.max);
  const auto ends = missingRayEnds(depth, k, T, 3.5, 1, &bounds, cfg.resolution);
  ASSERT_FALSE(ends.empty());
  for (const auto& e : ends) ASSERT_TRUE(bounds.contains(e) || (e - T.translation()).norm() > 3.49);
  cut.insert({}, ends, T.translation());
  EXPECT_EQ(unknown_in_band(cut), 0);
}

TEST(Map, RaysPassingASurfaceTheViewSeesKeepItsCells) {
  // View A (from above) sees two surface cells; view B looks along x and its rays pass
  // through both on their way to a surface right behind the first one.
  for (const int guard : {0, 1}) {
    MapConfig cfg;
    cfg.surface_guard = guard;
    OccupancyMap map(cfg);
    const Eigen::Vector3d near_cell(0.305, 0.005, 0.095), far_cell(0.605, 0.005, 0.095);
    map.insert({near_cell, far_cell}, {}, Eigen::Vector3d(0.0, 0.0, 1.0));
    ASSERT_EQ(map.cellAt(near_cell), OccupancyMap::OCCUPIED);
    ASSERT_EQ(map.cellAt(far_cell), OccupancyMap::OCCUPIED);
    for (int i = 0; i < 4; ++i)
      map.insert({Eigen::Vector3d(0.295, 0.005, 0.095)}, {}, Eigen::Vector3d(1.0, 0.005, 0.095));
    EXPECT_EQ(map.cellAt({0.295, 0.005, 0.095}), OccupancyMap::OCCUPIED);
    // Next to what B sees: kept with the guard, cleared without.
    EXPECT_EQ(map.cellAt(near_cell), guard ? OccupancyMap::OCCUPIED : OccupancyMap::FREE);
    // Far from it: B sees through it (what stood there has gone), guard or not.
    EXPECT_EQ(map.cellAt(far_cell), OccupancyMap::FREE);
    EXPECT_EQ(map.cellAt({0.805, 0.005, 0.095}), OccupancyMap::FREE);
  }
}

namespace {

// The dense grids of the two maps, cell by cell.
void expectSameGrid(const OccupancyMap& map, const reference::KeySetMap& ref,
                    const std::string& what) {
  Eigen::Vector3d oa, ob;
  std::array<uint32_t, 3> da, db;
  std::vector<uint8_t> ga, gb;
  map.toVoxelGrid(&oa, &da, &ga);
  ref.toVoxelGrid(&ob, &db, &gb);
  ASSERT_EQ(da, db) << what;
  ASSERT_EQ(oa, ob) << what;
  ASSERT_EQ(ga.size(), gb.size()) << what;
  size_t differ = 0, first = 0;
  for (size_t i = 0; i < ga.size(); ++i)
    if (ga[i] != gb[i] && differ++ == 0) first = i;
  EXPECT_EQ(differ, 0u) << what << ": first at index " << first << " (" << int(ga[first])
                        << " instead of " << int(gb[first]) << ")";
}

// The trees node by node (structure, keys, log-odds of the leaves and the inner nodes) and
// their binary serialisation.
void expectSameTree(const OccupancyMap& map, const reference::KeySetMap& ref,
                    const std::string& what) {
  const octomap::OcTree& a = map.tree();
  const octomap::OcTree& b = ref.tree();
  ASSERT_EQ(a.size(), b.size()) << what;
  auto ia = a.begin_tree(), ib = b.begin_tree();
  size_t nodes = 0, differ = 0;
  for (; ia != a.end_tree() && ib != b.end_tree(); ++ia, ++ib, ++nodes)
    if (ia.getKey() != ib.getKey() || ia.getDepth() != ib.getDepth() ||
        ia->getLogOdds() != ib->getLogOdds())
      ++differ;
  EXPECT_TRUE(ia == a.end_tree() && ib == b.end_tree()) << what;
  EXPECT_EQ(differ, 0u) << what << " (of " << nodes << " nodes)";
  EXPECT_TRUE(map.binaryData() == ref.binaryData()) << what;
  std::vector<int8_t> bytes;
  map.binaryData(&bytes);
  const std::string s = ref.binaryData();
  EXPECT_TRUE(bytes.size() == s.size() && std::memcmp(bytes.data(), s.data(), s.size()) == 0)
      << what;
}

// Views, the robot's boxes cleared after some of them, a reset; the two maps compared
// after every step.
void compareOnViews(const MapConfig& cfg, const std::vector<synthetic::View>& views,
                    const std::string& name, bool each_view) {
  OccupancyMap map(cfg);
  reference::KeySetMap ref(cfg);
  expectSameGrid(map, ref, name + " table base");
  for (size_t v = 0; v < views.size(); ++v) {
    const std::string what = name + " view " + std::to_string(v);
    map.insert(views[v].hits, views[v].clear_only, views[v].origin);
    ref.insert(views[v].hits, views[v].clear_only, views[v].origin);
    if (each_view) expectSameGrid(map, ref, what);
    if (v % 3 == 2) {
      for (const auto& b : synthetic::robotBoxes())
        EXPECT_EQ(map.clearBox(b.pose, b.size), ref.clearBox(b.pose, b.size)) << what;
      expectSameGrid(map, ref, what + " cleared");
    }
    if (v == views.size() / 2) expectSameTree(map, ref, what);
  }
  expectSameTree(map, ref, name + " end");
  // Views seen again after a reset.
  map.reset();
  ref.reset();
  const synthetic::View& v = views.back();
  map.insert(v.hits, v.clear_only, v.origin);
  ref.insert(v.hits, v.clear_only, v.origin);
  expectSameGrid(map, ref, name + " after reset");
  expectSameTree(map, ref, name + " after reset");
}

}  // namespace

TEST(Map, DenseUpdatesMatchTheKeySetReference) {
  // The node's map (1 cm, guard 1) on full 640x480 views.
  const std::vector<synthetic::View> all = synthetic::sceneViews(640, 480, 1);
  // Two from around the table, one from outside the bounds, the close one (the test's time).
  const std::vector<synthetic::View> views = {all[0], all[4], all[1], all[3]};
  size_t hits = 0, clears = 0;
  for (const auto& v : views) hits += v.hits.size(), clears += v.clear_only.size();
  ASSERT_GT(hits, 40000u);
  ASSERT_GT(clears, 400000u);
  compareOnViews(MapConfig(), views, "default", true);
  // What the scene leaves in the map: occupied box faces, free space, unknown behind.
  OccupancyMap map{MapConfig()};
  for (const auto& v : views) map.insert(v.hits, v.clear_only, v.origin);
  EXPECT_EQ(map.cellAt({0.30, 0.20, 0.075}), OccupancyMap::FREE);  // above the small cube
  EXPECT_EQ(map.cellAt({-0.255, 0.105, 0.195}), OccupancyMap::OCCUPIED);
  EXPECT_EQ(map.cellAt({0.0, 0.0, -0.02}), OccupancyMap::OCCUPIED);  // table base
  Eigen::Vector3d o;
  std::array<uint32_t, 3> dims;
  std::vector<uint8_t> grid;
  map.toVoxelGrid(&o, &dims, &grid);
  size_t count[3] = {0, 0, 0};
  for (const uint8_t c : grid) ++count[c];
  EXPECT_GT(count[OccupancyMap::OCCUPIED], 5000u);
  EXPECT_GT(count[OccupancyMap::FREE], 1000000u);
  EXPECT_GT(count[OccupancyMap::UNKNOWN], 1000000u);
}

TEST(Map, DenseUpdatesMatchTheReferenceInOtherConfigurations) {
  const std::vector<synthetic::View> all = synthetic::sceneViews(160, 120, 2);
  const std::vector<synthetic::View> views = {all[0], all[4], all[3], all[5]};
  // Bounds off the cells' grid by half a cell (the grid comes from the leaves then), a
  // smaller table, a wider surface guard.
  MapConfig odd;
  odd.min = Eigen::Vector3d(-1.105, -0.995, -0.055);
  odd.max = Eigen::Vector3d(1.095, 1.1, 1.495);
  odd.table_size_x = 1.6;
  odd.table_size_y = 1.8;
  odd.surface_guard = 2;
  compareOnViews(odd, views, "bounds off the grid, guard 2", false);
  // 2 cm cells, other probabilities, no surface guard.
  MapConfig coarse;
  coarse.resolution = 0.02;
  coarse.min = Eigen::Vector3d(-1.1, -1.1, -0.06);
  coarse.max = Eigen::Vector3d(1.1, 1.1, 1.5);
  coarse.prob_hit = 0.8;
  coarse.prob_miss = 0.3;
  coarse.surface_guard = 0;
  compareOnViews(coarse, views, "2 cm, guard 0", false);
}

namespace {
// The TCP looking down, turned by yaw about the vertical, then tilted by `tilt` about its
// own x axis; above (0.4, 0.2).
Eigen::Isometry3d tcpDown(double yaw, double tilt = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d R;
  R << c, s, 0, s, -c, 0, 0, 0, -1;  // TCP z down, turned by yaw
  T.linear() = R * Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.4, 0.2, 0.35);
  return T;
}

MountSighting sighting(const Eigen::Isometry3d& T, const Eigen::Vector3d& object,
                       const Eigen::Vector3d& offset) {
  return {T, object + T.linear() * offset};
}
}  // namespace

TEST(MountOffset, TwoViewsTurnedByHalfATurnTellTheHorizontalPart) {
  const Eigen::Vector3d object(0.4, 0.2, 0.03), offset(0.003, -0.004, 0.002);
  const Eigen::Isometry3d a = tcpDown(0.3), b = tcpDown(0.3 + M_PI);
  const MountSighting sa = sighting(a, object, offset), sb = sighting(b, object, offset);
  Eigen::Vector3d found = Eigen::Vector3d::Constant(9.0);
  int directions = 0;
  ASSERT_TRUE(estimateMountOffset({{sa, sb}}, 1.0, 0.02, &found, &directions));
  EXPECT_EQ(directions, 2);
  EXPECT_NEAR(found.x(), offset.x(), 1e-9);
  EXPECT_NEAR(found.y(), offset.y(), 1e-9);
  EXPECT_NEAR(found.z(), 0.0, 1e-9);  // along the axis of the turn: not observable
  // Taken out of a view (T_world_tcp * (q + offset - offset)), what remains is the z part.
  const Eigen::Vector3d corrected = a * (Eigen::Translation3d(-found) * (a.inverse() * sa.object));
  EXPECT_NEAR((corrected - object).norm(), 0.002, 1e-9);
  // Turned too little, or an object that moved (5 cm), or a single view: nothing.
  EXPECT_FALSE(
      estimateMountOffset({{sa, sighting(tcpDown(0.4), object, offset)}}, 1.0, 0.02, &found));
  MountSighting moved = sb;
  moved.object += Eigen::Vector3d(0.05, 0, 0);
  EXPECT_FALSE(estimateMountOffset({{sa, moved}}, 1.0, 0.02, &found));
  EXPECT_FALSE(estimateMountOffset({{sa}}, 1.0, 0.02, &found));
  EXPECT_NEAR(found.x(), offset.x(), 1e-9);  // untouched by the refusals
}

TEST(MountOffset, ATiltedViewTellsThePartAlongTheLook) {
  const Eigen::Vector3d offset(0.003, -0.004, 0.005);
  const Eigen::Vector3d cube(0.4, 0.2, 0.03), cylinder(0.1, -0.3, 0.05);
  // The half-turn pair on one object, a tilted look (30 degrees) at it, and another object
  // seen once more turned: all of it at once.
  const std::vector<std::vector<MountSighting>> groups = {
      {sighting(tcpDown(0.3), cube, offset), sighting(tcpDown(0.3 + M_PI), cube, offset),
       sighting(tcpDown(0.3, 30.0 * M_PI / 180.0), cube, offset)},
      {sighting(tcpDown(-1.0), cylinder, offset), sighting(tcpDown(-1.0 + M_PI), cylinder, offset)},
      {sighting(tcpDown(0.0), Eigen::Vector3d(0.6, 0.0, 0.02), offset)},  // once: no use
  };
  Eigen::Vector3d found = Eigen::Vector3d::Zero();
  int directions = 0;
  ASSERT_TRUE(estimateMountOffset(groups, 0.5, 0.02, &found, &directions));
  EXPECT_EQ(directions, 3);
  EXPECT_NEAR((found - offset).norm(), 0.0, 1e-9);
  // Noise of 0.3 mm on the tilted sighting moves the estimate by at most a few times that.
  std::vector<std::vector<MountSighting>> noisy = groups;
  noisy[0][2].object += Eigen::Vector3d(0.0003, -0.0003, 0.0003);
  ASSERT_TRUE(estimateMountOffset(noisy, 0.5, 0.02, &found, &directions));
  EXPECT_LT((found - offset).norm(), 0.0015);
  // Without the tilted look the part along it is not observable (stays 0).
  ASSERT_TRUE(estimateMountOffset({{groups[0][0], groups[0][1]}}, 0.5, 0.02, &found, &directions));
  EXPECT_EQ(directions, 2);
  EXPECT_NEAR(found.z(), 0.0, 1e-9);
}

TEST(Locate, ClusterDiameterDoesNotDependOnOrientation) {
  CloudRGB bar;
  for (int i = 0; i <= 330; ++i) {
    PointRGB p;
    const double t = i * 0.001 - 0.165;
    p.x = static_cast<float>(t * std::cos(0.6));
    p.y = static_cast<float>(t * std::sin(0.6));
    p.z = 0.0f;
    bar.push_back(p);
  }
  EXPECT_NEAR(clusterDiameter(bar), 0.33, 1e-4);
}
