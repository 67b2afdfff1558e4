// gtest on the config file loader (loadConfigDefaults) and on config/vision.yaml itself.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "euroc_vision/config.h"
#include "euroc_vision/locate.h"

using namespace euroc_vision;

namespace {

// `text` in a file of its own; removed with the object.
struct TempFile {
  explicit TempFile(const std::string& text) {
    char name[] = "/tmp/euroc_vision_config_XXXXXX";
    const int fd = mkstemp(name);
    path = name;
    if (fd >= 0) close(fd);
    std::ofstream(path) << text;
  }
  ~TempFile() { std::remove(path.c_str()); }
  std::string path;
};

bool load(const std::string& text, ConfigDefaults* out, std::string* error) {
  TempFile f(text);
  return loadConfigDefaults(f.path, out, error);
}

}  // namespace

TEST(Config, NestedMappingsAreFlattenedWithASlash) {
  ConfigDefaults d;
  std::string error;
  ASSERT_TRUE(
      load("world_frame: world\nprefix: \"/a/b\"\nresolution: 0.01\nseed: 0\n"
           "scene:\n  leaf: 0.005\n  correct_view: true\ntcp: {leaf: 0.003}\n",
           &d, &error))
      << error;
  EXPECT_EQ(d.size(), 7u);
  EXPECT_EQ(d.at("world_frame"), "world");
  EXPECT_EQ(d.at("prefix"), "/a/b");
  EXPECT_EQ(d.at("resolution"), "0.01");
  EXPECT_EQ(d.at("scene/leaf"), "0.005");
  EXPECT_EQ(d.at("scene/correct_view"), "true");
  EXPECT_EQ(d.at("tcp/leaf"), "0.003");
  EXPECT_EQ(d.count("scene"), 0u);
}

TEST(Config, BadFilesAreRefusedNamingTheFile) {
  ConfigDefaults d;
  std::string error;
  EXPECT_FALSE(loadConfigDefaults("/nonexistent/vision.yaml", &d, &error));
  EXPECT_NE(error.find("/nonexistent/vision.yaml"), std::string::npos) << error;
  const char* bad[] = {
      "a: [1, 2\n",           // no YAML
      "- 1\n- 2\n",           // no mapping
      "a: 1\nb: [1, 2]\n",    // a sequence
      "a:\n",                 // no value
      "a: ~\n",               // null
      "a: 1\na: 2\n",         // twice
      "s: {x: 1}\ns/x: 2\n",  // twice, once nested
      "",                     // empty
      "? [1]\n: 2\n",         // a key that is no name
  };
  for (const char* text : bad) {
    TempFile f(text);
    error.clear();
    EXPECT_FALSE(loadConfigDefaults(f.path, &d, &error)) << text;
    EXPECT_NE(error.find(f.path), std::string::npos) << text << ": " << error;
  }
}

TEST(Config, ValuesParseAsTheirParameterType) {
  double x = 0.0;
  int i = 0;
  bool b = false;
  std::string s;
  EXPECT_TRUE(parseConfigValue("-0.05", &x));
  EXPECT_DOUBLE_EQ(x, -0.05);
  EXPECT_TRUE(parseConfigValue("5", &x));
  EXPECT_DOUBLE_EQ(x, 5.0);
  EXPECT_FALSE(parseConfigValue("0.01m", &x));
  EXPECT_FALSE(parseConfigValue("nan", &x));
  EXPECT_FALSE(parseConfigValue("", &x));
  EXPECT_TRUE(parseConfigValue("-12", &i));
  EXPECT_EQ(i, -12);
  EXPECT_FALSE(parseConfigValue("6.0", &i));
  EXPECT_FALSE(parseConfigValue("true", &i));
  EXPECT_FALSE(parseConfigValue("99999999999", &i));
  EXPECT_TRUE(parseConfigValue("true", &b));
  EXPECT_TRUE(b);
  EXPECT_TRUE(parseConfigValue("False", &b));
  EXPECT_FALSE(b);
  EXPECT_FALSE(parseConfigValue("1", &b));
  EXPECT_TRUE(parseConfigValue("/euroc_interface_node/cameras", &s));
  EXPECT_EQ(s, "/euroc_interface_node/cameras");
}

// The node's file: it loads, and its locate parameters are defaultLocateParams' (which
// locate_offline uses to repeat the node's locate without ROS).
TEST(Config, VisionYamlHoldsTheLocateDefaults) {
  ConfigDefaults d;
  std::string error;
  ASSERT_TRUE(loadConfigDefaults(EUROC_VISION_CONFIG, &d, &error)) << error;
  for (const bool tcp : {false, true}) {
    const std::string s = tcp ? "tcp/" : "scene/";
    const LocateParams l = defaultLocateParams(tcp);
    auto num = [&](const std::string& name, double want) {
      double v = 0.0;
      ASSERT_EQ(d.count(s + name), 1u) << s << name;
      ASSERT_TRUE(parseConfigValue(d.at(s + name), &v)) << s << name;
      EXPECT_DOUBLE_EQ(v, want) << s << name;
    };
    auto integer = [&](const std::string& name, int want) {
      int v = 0;
      ASSERT_EQ(d.count(s + name), 1u) << s << name;
      ASSERT_TRUE(parseConfigValue(d.at(s + name), &v)) << s << name;
      EXPECT_EQ(v, want) << s << name;
    };
    auto flag = [&](const std::string& name, bool want) {
      bool v = false;
      ASSERT_EQ(d.count(s + name), 1u) << s << name;
      ASSERT_TRUE(parseConfigValue(d.at(s + name), &v)) << s << name;
      EXPECT_EQ(v, want) << s << name;
    };
    num("leaf", l.leaf);
    num("cluster_tolerance", l.cluster_tolerance);
    integer("min_cluster_points", l.min_cluster_points);
    num("size_tolerance", l.size_tolerance);
    num("normal_radius", l.normal_radius);
    num("feature_radius", l.feature_radius);
    num("max_correspondence", l.max_correspondence);
    num("icp_max_correspondence", l.icp_max_correspondence);
    num("inlier_threshold", l.inlier_threshold);
    num("min_inlier_ratio", l.min_inlier_ratio);
    num("unreliable_normal_curvature", l.unreliable_normal_curvature);
    num("min_fitness", l.min_fitness);
    integer("max_icp_points", l.max_icp_points);
    integer("ransac_iterations", l.ransac_iterations);
    integer("yaw_seeds", l.yaw_seeds);
    num("feature_spacing", l.feature_spacing);
    num("model_spacing", l.model_spacing);
    num("icp_model_spacing", l.icp_model_spacing);
    flag("axis_seeds", l.axis_seeds);
    integer("seed_keep", l.seed_keep);
    num("seed_accept_inliers", l.seed_accept_inliers);
    num("seed_accept_fitness", l.seed_accept_fitness);
    integer("max_dense_points", l.max_dense_points);
    integer("outline_iterations", l.outline_iterations);
    integer("outline_shift", l.outline_shift);
    num("outline_max_distance", l.outline_max_distance);
    num("outline_score_margin", l.outline_score_margin);
    num("outline_face_cos", l.outline_face_cos);
    num("outline_face_share", l.outline_face_share);
    num("rest_snap_angle", l.rest_snap_angle);
    num("rest_contact_distance", l.rest_contact_distance);
    num("rest_score_margin", l.rest_score_margin);
    flag("rest_outline", l.rest_outline);
  }
}
