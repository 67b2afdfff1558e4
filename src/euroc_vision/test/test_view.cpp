// gtest on processView (the capture's processing of a view, without ROS) and the map and
// object cloud updates that follow it, on small synthetic views: a camera straight above a
// 2 m x 2 m table that holds boxes of one colour each.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "euroc_vision/view.h"
#include "synthetic_views.h"

using namespace euroc_vision;

namespace {

struct Body {
  synthetic::Box box;
  std::array<uint8_t, 3> rgb;
};

const std::array<uint8_t, 3> kRed{220, 20, 20}, kGreen{20, 200, 20}, kGrey{128, 128, 128};

// A depth camera (and an RGB camera at the same place) h above (x, y), looking straight
// down (optical z = -world z, x along world x).
Eigen::Isometry3d lookingDown(double x, double y, double h) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = Eigen::Vector3d(x, y, h);
  return T;
}

Intrinsics camera(int w, int h) {
  Intrinsics k;
  k.width = w;
  k.height = h;
  k.fx = k.fy = w / (2 * std::tan(0.5));  // 1 rad across
  k.cx = w / 2.0 - 0.5;
  k.cy = h / 2.0 - 0.5;
  return k;
}

// The view of the bodies and the table top (z = 0, |x|, |y| < 1, grey) from T_world_depth
// (true pose); depth exact, one frame.
ViewInput render(const std::vector<Body>& bodies, const Eigen::Isometry3d& T_true, int w, int h) {
  ViewInput in;
  in.k_depth = in.k_rgb = camera(w, h);
  in.T_world_depth = T_true;
  DepthImage d;
  d.width = w;
  d.height = h;
  d.data.assign(static_cast<size_t>(w) * h, std::numeric_limits<float>::quiet_NaN());
  in.rgb.width = w;
  in.rgb.height = h;
  in.rgb.data.assign(static_cast<size_t>(w) * h * 3, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector3d ray((u - in.k_depth.cx) / in.k_depth.fx,
                                (v - in.k_depth.cy) / in.k_depth.fy, 1.0);
      const Eigen::Vector3d o = T_true.translation(), dir = (T_true.linear() * ray).normalized();
      double t = std::numeric_limits<double>::infinity();
      std::array<uint8_t, 3> colour = kGrey;
      for (const Body& b : bodies) {
        const double tb = synthetic::rayBox(b.box, o, dir);
        if (tb < t) t = tb, colour = b.rgb;
      }
      const double tt = -o.z() / dir.z();
      const Eigen::Vector3d p = o + tt * dir;
      if (tt > 0 && tt < t && std::abs(p.x()) < 1.0 && std::abs(p.y()) < 1.0)
        t = tt, colour = kGrey;
      if (!std::isfinite(t)) continue;
      d.data[v * w + u] = static_cast<float>(t / ray.norm());  // depth along optical z
      for (int c = 0; c < 3; ++c) in.rgb.data[(v * w + u) * 3 + c] = colour[c];
    }
  in.depth = {d, d};
  in.table_size_x = in.table_size_y = 2.0;
  return in;
}

SensorConfig sensorConfig() {
  SensorConfig s;
  s.leaf = 0.005;
  s.table_height = 0.008;
  s.min_range = 0.1;
  s.max_range = 3.0;
  s.occlusion_tolerance = 0.01;
  s.self_filter_margin = 0.01;
  s.stale_tolerance = 0.015;
  s.stale_margin = 0.005;
  s.locate = defaultLocateParams(true);
  return s;
}

ViewSettings viewSettings() {
  ViewSettings v;
  v.held_margin = 0.005;
  v.held_colour_margin = 0.02;
  v.robot_clear_margin = 0.01;
  v.free_ray_stride = 2;
  return v;
}

std::map<std::string, ColorClass> classesOf(const std::vector<std::string>& hexes) {
  SceneDescription desc;
  for (const std::string& hex : hexes) {
    ObjectSpec o;
    o.name = hex;
    o.color_hex = hex;
    for (int i = 0; i < 3; ++i) o.rgb[i] = std::stoi(hex.substr(2 * i, 2), nullptr, 16);
    desc.objects[hex] = o;
  }
  return colorClasses(desc, 25.0, 0.45, 0.15);
}

OccupancyMap tableMap() {
  MapConfig mc;
  mc.resolution = 0.01;
  mc.min = Eigen::Vector3d(-1.1, -1.1, -0.05);
  mc.max = Eigen::Vector3d(1.1, 1.1, 1.0);
  return OccupancyMap(mc);
}

void setBounds(const OccupancyMap& map, ViewInput* in) {
  in->map_bounds = Eigen::AlignedBox3d(map.config().min, map.config().max);
  in->map_resolution = map.config().resolution;
}

Primitive primitive(const synthetic::Box& b) {
  Primitive p;
  p.type = Shape::BOX;
  p.pose = b.pose;
  p.size = b.size;
  return p;
}

}  // namespace

// A red 5 cm cube straight below the camera: every pixel deprojects; the pixels on the cube's
// top are the hits and the red object points, voxelized on its top face; the table is fitted
// and clears its rays; the map is occupied at the top face, free above it and on the table.
TEST(ProcessView, TableAndABoxOfOneColour) {
  const synthetic::Box cube = synthetic::makeBox(0.0, 0.0, 0.025, 0.0, 0.05, 0.05, 0.05);
  const int w = 200, h = 150;  // 4 mm pixels at the cube's top: more than one per voxel
  ViewInput in = render({{cube, kRed}}, lookingDown(0.0, 0.0, 0.8), w, h);
  in.classes = classesOf({"ff0000"});
  size_t on_top = 0;  // pixels that see the cube (its top face only, from straight above)
  for (const float d : in.depth[0].data) on_top += d < 0.8f - 0.01f;
  ASSERT_GT(on_top, 121u);
  OccupancyMap map = tableMap();
  setBounds(map, &in);
  const SensorConfig sensor = sensorConfig();
  const ProcessedView v = processView(in, sensor, viewSettings());

  EXPECT_EQ(v.cloud->size(), static_cast<size_t>(w * h));
  EXPECT_EQ(v.correction_note, "off");
  EXPECT_TRUE(v.plane.fitted);
  EXPECT_NEAR(v.plane.coefficients.z(), 1.0, 1e-6);
  EXPECT_NEAR(v.plane.coefficients.w(), 0.0, 1e-4);
  EXPECT_EQ(v.table_points, w * h - on_top);
  EXPECT_LT(v.noise, 1e-4);  // exact depth
  EXPECT_EQ(v.hits.size(), on_top);
  EXPECT_NEAR((v.origin - Eigen::Vector3d(0, 0, 0.8)).norm(), 0.0, 1e-12);
  // The object cloud: the top face, red, voxelized at 5 mm (10 x 10 cells, 11 x 11 at most).
  ASSERT_EQ(v.counts.size(), 1u);
  EXPECT_EQ(v.counts.at("ff0000"), v.objects->size());
  EXPECT_GE(v.objects->size(), 100u);
  EXPECT_LE(v.objects->size(), 121u);
  for (const auto& p : *v.objects) {
    EXPECT_NEAR(p.z, 0.05, 1e-4);
    EXPECT_LE(std::abs(p.x), 0.025 + 1e-4);
    EXPECT_LE(std::abs(p.y), 0.025 + 1e-4);
    EXPECT_EQ(p.r, kRed[0]);
  }

  insertView(v, {}, {}, viewSettings(), &map);
  EXPECT_EQ(map.cellAt(v.hits[v.hits.size() / 2]), OccupancyMap::OCCUPIED);
  EXPECT_EQ(map.cellAt(Eigen::Vector3d(0.0, 0.0, 0.4)), OccupancyMap::FREE);       // the ray
  EXPECT_EQ(map.cellAt(Eigen::Vector3d(0.2, 0.15, 0.02)), OccupancyMap::FREE);     // table
  EXPECT_EQ(map.cellAt(Eigen::Vector3d(0.0, 0.0, 0.015)), OccupancyMap::UNKNOWN);  // in it

  // The sensor's object cloud: the view's points.
  CloudRGB::Ptr objects(new CloudRGB);
  size_t stale = 1;
  mergeView(v, Eigen::Isometry3d::Identity(), true, sensor, &objects, &stale);
  EXPECT_EQ(objects->size(), v.objects->size());
  EXPECT_EQ(stale, 0u);
}

// The robot's link and the object it holds: neither is a hit nor in the object cloud; the
// link's points clear their rays; the held cube's colour near the TCP goes too where its
// model (1.5 cm off its real place in the fingers) misses it; the map is free in both.
TEST(ProcessView, RobotAndHeldObjectAreNoObstacles) {
  const synthetic::Box red = synthetic::makeBox(-0.15, 0.1, 0.025, 0.3, 0.05, 0.05, 0.05);
  const synthetic::Box link = synthetic::makeBox(0.2, -0.15, 0.2, 0.0, 0.08, 0.08, 0.4);
  const synthetic::Box held = synthetic::makeBox(0.05, 0.15, 0.3, 0.0, 0.05, 0.05, 0.05);
  ViewInput in =
      render({{red, kRed}, {link, kGrey}, {held, kGreen}}, lookingDown(0.0, 0.0, 0.8), 160, 120);
  in.classes = classesOf({"ff0000", "00ff00"});
  OccupancyMap map = tableMap();
  setBounds(map, &in);
  in.robot = {primitive(link)};
  Primitive model = primitive(held);
  model.pose.translation().x() += 0.015;
  in.held = {model};
  const ProcessedView without_colour = processView(in, sensorConfig(), viewSettings());
  EXPECT_GT(without_colour.counts.count("00ff00"), 0u);  // the model misses a strip of it
  in.held_colour = true;
  in.held_class = in.classes.at("00ff00");
  in.tcp = held.pose.translation() + Eigen::Vector3d(0, 0, 0.04);
  const ProcessedView v = processView(in, sensorConfig(), viewSettings());

  EXPECT_GT(v.robot_points, 50u);
  EXPECT_GT(v.held_colour_removed, 0u);
  EXPECT_EQ(v.counts.count("00ff00"), 0u);
  ASSERT_EQ(v.counts.count("ff0000"), 1u);
  EXPECT_EQ(v.counts.at("ff0000"), v.objects->size());
  for (const auto& p : v.hits) {
    EXPECT_FALSE(insidePrimitive(in.robot[0], p, 0.005));
    EXPECT_FALSE(insidePrimitive(primitive(held), p, 0.005));
  }
  // The robot's points clear their rays, as the table's do (every pixel has a return).
  EXPECT_EQ(v.clear_only.size(), v.robot_points + v.table_points);

  insertView(v, in.robot, in.held, viewSettings(), &map);
  EXPECT_EQ(map.cellAt(link.pose.translation()), OccupancyMap::FREE);
  EXPECT_EQ(map.cellAt(model.pose.translation()), OccupancyMap::FREE);
  // The red cube's top is occupied (the hit nearest to its centre).
  const Eigen::Vector3d top(-0.15, 0.1, 0.05);
  Eigen::Vector3d nearest = v.hits.front();
  for (const auto& p : v.hits)
    if ((p - top).norm() < (nearest - top).norm()) nearest = p;
  EXPECT_LT((nearest - top).norm(), 0.005);
  EXPECT_EQ(map.cellAt(nearest), OccupancyMap::OCCUPIED);
}

// A view believed 1 cm too high sees the table at z = 1 cm: the correction (table only) moves
// the view and the camera down by it.
TEST(ProcessView, TheTableCorrectsTheView) {
  const synthetic::Box cube = synthetic::makeBox(0.1, 0.0, 0.025, 0.0, 0.05, 0.05, 0.05);
  ViewInput in = render({{cube, kRed}}, lookingDown(0.0, 0.0, 0.8), 160, 120);
  in.T_world_depth.translation().z() += 0.01;
  in.classes = classesOf({"ff0000"});
  OccupancyMap map = tableMap();
  setBounds(map, &in);
  SensorConfig sensor = sensorConfig();
  sensor.correct_view = true;
  const ProcessedView v = processView(in, sensor, viewSettings());
  ASSERT_TRUE(v.corrected) << v.correction_note;
  EXPECT_NEAR(v.correction.translation().z(), -0.01, 1e-4);
  EXPECT_NEAR(v.T_world_depth.translation().z(), 0.8, 1e-4);
  EXPECT_NEAR(v.plane.coefficients.w(), 0.0, 1e-4);
  EXPECT_NE(v.correction_note.find("no robot in view: table only"), std::string::npos);
  size_t top = 0;  // the object points on the cube's top face (the others on its side)
  for (const auto& p : *v.objects) top += std::abs(p.z - 0.05) < 2e-4;
  EXPECT_GT(top, v.objects->size() / 2);
}

// The cube taken away: the next view sees the table where it stood, and its points leave the
// object cloud (stale).
TEST(ProcessView, WhatTheNextViewSeesPastIsDropped) {
  const synthetic::Box cube = synthetic::makeBox(0.0, 0.05, 0.025, 0.0, 0.05, 0.05, 0.05);
  const SensorConfig sensor = sensorConfig();
  OccupancyMap map = tableMap();
  ViewInput first = render({{cube, kRed}}, lookingDown(0.0, 0.0, 0.8), 160, 120);
  first.classes = classesOf({"ff0000"});
  setBounds(map, &first);
  const ProcessedView a = processView(first, sensor, viewSettings());
  CloudRGB::Ptr objects(new CloudRGB);
  size_t stale = 0;
  mergeView(a, Eigen::Isometry3d::Identity(), true, sensor, &objects, &stale);
  ASSERT_GT(objects->size(), 50u);
  ViewInput second = render({}, lookingDown(0.02, 0.0, 0.8), 160, 120);
  second.classes = first.classes;
  setBounds(map, &second);
  const ProcessedView b = processView(second, sensor, viewSettings());
  EXPECT_TRUE(b.objects->empty());
  const size_t before = objects->size();
  mergeView(b, Eigen::Isometry3d::Identity(), false, sensor, &objects, &stale);
  EXPECT_EQ(stale, before);
  EXPECT_TRUE(objects->empty());
}

TEST(ProcessView, LocateParamsFromTheViewsNoiseAndTable) {
  SensorConfig sensor = sensorConfig();
  sensor.inlier_noise_factor = 3.0;
  sensor.rest_on_table = true;
  const LocateParams quiet = viewLocateParams(sensor, 0.0005, Eigen::Vector4d::Zero());
  EXPECT_EQ(quiet.decision_threshold, sensor.locate.inlier_threshold);
  EXPECT_EQ(quiet.support_normal.norm(), 0.0);
  const LocateParams noisy = viewLocateParams(sensor, 0.002, Eigen::Vector4d(0, 0, 1, -0.001));
  EXPECT_DOUBLE_EQ(noisy.decision_threshold, 0.006);
  EXPECT_EQ(noisy.support_normal, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(noisy.support_offset, -0.001);
  sensor.rest_on_table = false;
  EXPECT_EQ(viewLocateParams(sensor, 0.002, Eigen::Vector4d(0, 0, 1, 0)).support_normal.norm(),
            0.0);
}

// A camera 1 m above the table: its own view is used; the same view with 3 cm of depth
// noise on every pixel is refused as too noisy, and says so; with no bound set, or too
// little table in view, nothing is refused.
TEST(ProcessView, AViewWithHeavyDepthNoiseIsRefused) {
  SensorConfig sensor = sensorConfig();
  sensor.max_table_noise = 0.008;
  ViewInput in = render({}, lookingDown(0.0, 0.0, 1.0), 160, 120);
  std::string why;
  const ProcessedView quiet = processView(in, sensor, viewSettings());
  ASSERT_GE(quiet.table_points, kNoiseTablePoints);
  EXPECT_FALSE(tooNoisy(quiet, sensor, &why));
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.03f);
  for (DepthImage& d : in.depth)
    for (float& z : d.data)
      if (std::isfinite(z)) z += noise(rng);
  const ProcessedView noisy = processView(in, sensor, viewSettings());
  EXPECT_TRUE(tooNoisy(noisy, sensor, &why));
  EXPECT_NE(why.find("frames too noisy"), std::string::npos) << why;
  SensorConfig unbounded = sensor;
  unbounded.max_table_noise = 0.0;
  EXPECT_FALSE(tooNoisy(noisy, unbounded, &why));
  ProcessedView little = noisy;
  little.table_points = kNoiseTablePoints - 1;
  EXPECT_FALSE(tooNoisy(little, sensor, &why));
}
