#include "euroc_vision/vision_ros.h"

#include <euroc_msgs/Octomap.h>
#include <euroc_msgs/VoxelGrid.h>
#include <pcl/common/transforms.h>
#include <pcl_conversions/pcl_conversions.h>
#include <ros/package.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <urdf/model.h>
#include <visualization_msgs/MarkerArray.h>

#include <chrono>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace euroc_vision {
namespace {

const char* kLogger = "euroc_vision";
// The largest sphere a locate may leave out (LocateObject.exclude_radii), m: more than an
// object of the challenge, less than the table.
constexpr double kMaxExcludeRadius = 1.0;

Intrinsics toIntrinsics(const sensor_msgs::CameraInfo& info) {
  Intrinsics k;
  k.width = static_cast<int>(info.width);
  k.height = static_cast<int>(info.height);
  k.fx = info.K[0];
  k.fy = info.K[4];
  k.cx = info.K[2];
  k.cy = info.K[5];
  return k;
}

bool toDepth(const sensor_msgs::Image& img, DepthImage* out, std::string* why) {
  if (img.encoding != "32FC1" || img.is_bigendian || img.step < img.width * 4 ||
      img.data.size() < static_cast<size_t>(img.step) * img.height)
    return (*why = "depth image must be 32FC1 little-endian, got '" + img.encoding + "'", false);
  out->width = static_cast<int>(img.width);
  out->height = static_cast<int>(img.height);
  out->data.resize(static_cast<size_t>(img.width) * img.height);
  for (uint32_t v = 0; v < img.height; ++v)
    std::memcpy(&out->data[static_cast<size_t>(v) * img.width], &img.data[v * img.step],
                img.width * 4);
  return true;
}

bool toRgb(const sensor_msgs::Image& img, RgbImage* out, std::string* why) {
  const bool bgr = img.encoding == "bgr8";
  if ((img.encoding != "rgb8" && !bgr) || img.step < img.width * 3 ||
      img.data.size() < static_cast<size_t>(img.step) * img.height)
    return (*why = "colour image must be rgb8, got '" + img.encoding + "'", false);
  out->width = static_cast<int>(img.width);
  out->height = static_cast<int>(img.height);
  out->data.resize(static_cast<size_t>(img.width) * img.height * 3);
  for (uint32_t v = 0; v < img.height; ++v)
    for (uint32_t u = 0; u < img.width; ++u)
      for (int c = 0; c < 3; ++c)
        out->data[(static_cast<size_t>(v) * img.width + u) * 3 + c] =
            img.data[v * img.step + u * 3 + (bgr ? 2 - c : c)];
  return true;
}

const char* typeName(double) { return "a number"; }
const char* typeName(int) { return "an integer"; }
const char* typeName(bool) { return "true or false"; }
const char* typeName(const std::string&) { return "a string"; }

}  // namespace

template <typename T>
T VisionNode::fileDefault(const std::string& key) const {
  const auto it = defaults_.find(key);
  if (it == defaults_.end())
    throw std::runtime_error(config_path_ + " names no parameter " + key +
                             " (every parameter of the node has its default there)");
  T value{};
  if (!parseConfigValue(it->second, &value))
    throw std::runtime_error(config_path_ + ": " + key + ": '" + it->second + "' is not " +
                             typeName(value));
  return value;
}

// The parameter's value, or the file's default when it is not set; one that is set but of
// another type (a bool where an integer is wanted, a string for a number) is named in a
// warning instead of being dropped without a word.
template <typename T>
T VisionNode::param(const ros::NodeHandle& nh, const std::string& name) const {
  const std::string full = nh.resolveName(name);
  const std::string base = pnh_.getNamespace() + "/";
  const T fallback =
      fileDefault<T>(full.compare(0, base.size(), base) == 0 ? full.substr(base.size())
                                                             : name);  // (nh is pnh_ or below it)
  T value{};
  if (nh.getParam(name, value)) return value;
  if (nh.hasParam(name))
    ROS_WARN("parameter %s is set but not as %s: its default is used", full.c_str(),
             typeName(fallback));
  return fallback;
}

namespace {

Primitive fromUrdf(const urdf::Geometry& g, const urdf::Pose& origin, bool* ok) {
  Primitive p;
  *ok = true;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(origin.position.x, origin.position.y, origin.position.z);
  T.linear() =
      Eigen::Quaterniond(origin.rotation.w, origin.rotation.x, origin.rotation.y, origin.rotation.z)
          .toRotationMatrix();
  p.pose = T;
  if (g.type == urdf::Geometry::BOX) {
    const auto& b = static_cast<const urdf::Box&>(g);
    p.type = Shape::BOX;
    p.size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
  } else if (g.type == urdf::Geometry::CYLINDER) {
    const auto& c = static_cast<const urdf::Cylinder&>(g);
    p.type = Shape::CYLINDER;
    p.radius = c.radius;
    p.length = c.length;
  } else if (g.type == urdf::Geometry::SPHERE) {
    p.type = Shape::SPHERE;
    p.radius = static_cast<const urdf::Sphere&>(g).radius;
  } else {
    *ok = false;
  }
  return p;
}

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& T) { return tf2::toMsg(T); }

}  // namespace

VisionNode::VisionNode(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), tf_buffer_(ros::Duration(30.0)), tf_listener_(tf_buffer_) {
  const std::string package = ros::package::getPath("euroc_vision");
  if (package.empty())
    throw std::runtime_error(
        "package euroc_vision not found (ROS_PACKAGE_PATH): no config/vision.yaml");
  config_path_ = package + "/config/vision.yaml";
  std::string error;
  if (!loadConfigDefaults(config_path_, &defaults_, &error)) throw std::runtime_error(error);
  readParams();
  advertise();
  ROS_INFO_NAMED(kLogger, "euroc_vision ready (resolution %.3f m)", resolution_);
}

void VisionNode::readParams() {
  world_frame_ = param<std::string>(pnh_, "world_frame");
  camera_prefix_ = param<std::string>(pnh_, "camera_prefix");
  frame_timeout_ = param<double>(pnh_, "frame_timeout");
  wall_timeout_ = param<double>(pnh_, "wall_timeout");
  view_settings_.held_margin = param<double>(pnh_, "held_object_margin");
  view_settings_.held_colour_margin = param<double>(pnh_, "held_colour_margin");
  view_settings_.robot_clear_margin = param<double>(pnh_, "robot_clear_margin");
  view_settings_.free_ray_stride = param<int>(pnh_, "free_ray_stride");
  still_translation_ = param<double>(pnh_, "still_translation");
  still_rotation_ = param<double>(pnh_, "still_rotation");
  hue_tolerance_ = param<double>(pnh_, "hue_tolerance");
  min_saturation_ = param<double>(pnh_, "min_saturation");
  min_value_ = param<double>(pnh_, "min_value");
  resolution_ = param<double>(pnh_, "resolution");
  map_margin_ = param<double>(pnh_, "map_margin");
  map_z_min_ = param<double>(pnh_, "map_z_min");
  map_z_max_ = param<double>(pnh_, "map_z_max");
  const int seed = param<int>(pnh_, "seed");
  if (!(resolution_ > 0.0)) {
    const double fallback = fileDefault<double>("resolution");
    if (!(fallback > 0.0)) throw std::runtime_error(config_path_ + ": resolution must be > 0");
    ROS_ERROR_NAMED(kLogger, "~resolution must be > 0; using %g (%s)", fallback,
                    config_path_.c_str());
    resolution_ = fallback;
  }
  for (const std::string name : {"scene", "tcp"}) sensors_[name] = readSensorConfig(name, seed);

  MapConfig mc;
  mc.resolution = resolution_;
  mc.surface_guard = param<int>(pnh_, "surface_guard");
  mc.prob_hit = param<double>(pnh_, "map_prob_hit");
  mc.prob_miss = param<double>(pnh_, "map_prob_miss");
  mc.clamp_min = param<double>(pnh_, "map_clamp_min");
  mc.clamp_max = param<double>(pnh_, "map_clamp_max");
  const std::string problem = mapProbabilitiesProblem(mc);
  if (!problem.empty()) {
    mc.prob_hit = fileDefault<double>("map_prob_hit");
    mc.prob_miss = fileDefault<double>("map_prob_miss");
    mc.clamp_min = fileDefault<double>("map_clamp_min");
    mc.clamp_max = fileDefault<double>("map_clamp_max");
    const std::string again = mapProbabilitiesProblem(mc);
    if (!again.empty()) throw std::runtime_error(config_path_ + ": map_*: " + again);
    ROS_ERROR_NAMED(kLogger,
                    "~map_prob_hit, ~map_prob_miss, ~map_clamp_min, ~map_clamp_max: %s; "
                    "using %s's values",
                    problem.c_str(), config_path_.c_str());
  }
  map_.reset(new OccupancyMap(mc));

  // A private parameter the file does not name is read by no one: most likely a typo.
  std::vector<std::string> names;
  const std::string prefix = pnh_.getNamespace() + "/";
  if (pnh_.getParamNames(names))
    for (const std::string& full : names)
      if (full.compare(0, prefix.size(), prefix) == 0 &&
          defaults_.count(full.substr(prefix.size())) == 0)
        ROS_WARN_NAMED(kLogger, "parameter %s is not one of %s and is ignored", full.c_str(),
                       config_path_.c_str());
}

SensorConfig VisionNode::readSensorConfig(const std::string& name, int seed) const {
  const bool tcp = name == "tcp";
  SensorConfig s;
  s.rgb_camera = name + "_rgb_cam";
  s.depth_camera = name + "_depth_cam";
  ros::NodeHandle sn(pnh_, name);
  s.frames = param<int>(sn, "frames");
  s.leaf = param<double>(sn, "leaf");
  s.table_height = param<double>(sn, "table_height");
  s.min_range = param<double>(sn, "min_range");
  s.max_range = param<double>(sn, "max_range");
  s.occlusion_tolerance = param<double>(sn, "occlusion_tolerance");
  // The scene cameras see the robot from afar, through the mast's calibration error.
  s.self_filter_margin = param<double>(sn, "self_filter_margin");
  s.stale_tolerance = param<double>(sn, "stale_tolerance");
  s.stale_margin = param<double>(sn, "stale_margin");
  // The scene views are corrected by the table and the robot they see (README).
  s.correct_view = param<bool>(sn, "correct_view");
  s.correct_with_robot = param<bool>(sn, "correct_with_robot");
  s.correction.robot_band = param<double>(sn, "correction_robot_band");
  s.correction.max_translation = param<double>(sn, "correction_max_translation");
  s.correction.max_rotation = param<double>(sn, "correction_max_rotation");
  s.mount_offset = param<bool>(sn, "mount_offset");
  s.mount_offset_max = param<double>(sn, "mount_offset_max");
  s.mount_offset_min_turn = param<double>(sn, "mount_offset_min_turn");
  s.mount_offset_moved = param<double>(sn, "mount_offset_moved");
  s.inlier_noise_factor = param<double>(sn, "inlier_noise_factor");
  s.max_table_noise = param<double>(sn, "max_table_noise");
  // The fields that are no parameters (icp_iterations, ransac_samples, ...) as
  // defaultLocateParams has them; the parameters from the server or the file.
  LocateParams& l = s.locate;
  l = defaultLocateParams(tcp);
  l.leaf = s.leaf;
  l.cluster_tolerance = param<double>(sn, "cluster_tolerance");
  l.min_cluster_points = param<int>(sn, "min_cluster_points");
  l.size_tolerance = param<double>(sn, "size_tolerance");
  l.normal_radius = param<double>(sn, "normal_radius");
  l.feature_radius = param<double>(sn, "feature_radius");
  l.max_correspondence = param<double>(sn, "max_correspondence");
  l.icp_max_correspondence = param<double>(sn, "icp_max_correspondence");
  l.inlier_threshold = param<double>(sn, "inlier_threshold");
  l.min_inlier_ratio = param<double>(sn, "min_inlier_ratio");
  l.unreliable_normal_curvature = param<double>(sn, "unreliable_normal_curvature");
  l.min_fitness = param<double>(sn, "min_fitness");
  l.max_icp_points = param<int>(sn, "max_icp_points");
  l.ransac_iterations = param<int>(sn, "ransac_iterations");
  l.yaw_seeds = param<int>(sn, "yaw_seeds");
  l.feature_spacing = param<double>(sn, "feature_spacing");
  l.model_spacing = param<double>(sn, "model_spacing");
  l.icp_model_spacing = param<double>(sn, "icp_model_spacing");
  l.axis_seeds = param<bool>(sn, "axis_seeds");
  l.seed_keep = param<int>(sn, "seed_keep");
  l.seed_accept_inliers = param<double>(sn, "seed_accept_inliers");
  l.seed_accept_fitness = param<double>(sn, "seed_accept_fitness");
  l.max_dense_points = param<int>(sn, "max_dense_points");
  l.outline_iterations = param<int>(sn, "outline_iterations");
  l.outline_shift = param<int>(sn, "outline_shift");
  l.outline_max_distance = param<double>(sn, "outline_max_distance");
  l.outline_score_margin = param<double>(sn, "outline_score_margin");
  l.outline_face_cos = param<double>(sn, "outline_face_cos");
  l.outline_face_share = param<double>(sn, "outline_face_share");
  s.rest_on_table = param<bool>(sn, "rest_on_table");
  l.rest_snap_angle = param<double>(sn, "rest_snap_angle");
  l.rest_contact_distance = param<double>(sn, "rest_contact_distance");
  l.rest_score_margin = param<double>(sn, "rest_score_margin");
  l.rest_outline = param<bool>(sn, "rest_outline");
  l.seed = static_cast<unsigned>(seed);
  return s;
}

void VisionNode::advertise() {
  octomap_pub_ = pnh_.advertise<euroc_msgs::Octomap>("octomap", 1, true);
  voxels_pub_ = pnh_.advertise<euroc_msgs::VoxelGrid>("voxels", 1, true);
  map_cells_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("map_cells", 1, true);
  cloud_pub_ = pnh_.advertise<sensor_msgs::PointCloud2>("cloud", 1, true);
  located_pub_ = pnh_.advertise<sensor_msgs::PointCloud2>("located", 1, true);
  markers_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("markers", 1, true);
  description_sub_ = nh_.subscribe("/euroc/description", 1, &VisionNode::onDescription, this);
  grip_sub_ = nh_.subscribe("/euroc_observer/grip", 1, &VisionNode::onGrip, this);
  capture_srv_ = pnh_.advertiseService("capture", &VisionNode::onCapture, this);
  locate_srv_ = pnh_.advertiseService("locate", &VisionNode::onLocate, this);
  clear_srv_ = pnh_.advertiseService("clear_box", &VisionNode::onClearBox, this);
  fill_srv_ = pnh_.advertiseService("fill_boxes", &VisionNode::onFillBoxes, this);
  reset_srv_ = pnh_.advertiseService("reset", &VisionNode::onReset, this);
}

void VisionNode::onDescription(const std_msgs::String::ConstPtr& msg) {
  SceneDescription desc;
  std::string error;
  if (!parseDescription(msg->data, &desc, &error)) {
    ROS_ERROR_NAMED(kLogger, "ignoring the description: %s", error.c_str());
    return;
  }
  std::map<std::string, Symmetries> sym;
  for (const auto& kv : desc.objects) sym[kv.first] = findSymmetries(kv.second.shapes);
  std::lock_guard<std::mutex> lock(mutex_);
  description_ = desc;
  have_description_ = true;
  classes_ = colorClasses(desc, hue_tolerance_, min_saturation_, min_value_);
  symmetries_ = sym;
  MapConfig mc = map_->config();
  mc.table_size_x = desc.table_size_x;
  mc.table_size_y = desc.table_size_y;
  const double r = resolution_;
  mc.min = Eigen::Vector3d(std::floor((-desc.table_size_x / 2 - map_margin_) / r) * r,
                           std::floor((-desc.table_size_y / 2 - map_margin_) / r) * r,
                           std::floor(map_z_min_ / r) * r);
  mc.max = Eigen::Vector3d(std::ceil((desc.table_size_x / 2 + map_margin_) / r) * r,
                           std::ceil((desc.table_size_y / 2 + map_margin_) / r) * r,
                           std::ceil(map_z_max_ / r) * r);
  map_.reset(new OccupancyMap(mc));
  clouds_.clear();
  corrections_.clear();
  mount_offset_known_ = false;
  mount_offset_ = Eigen::Vector3d::Zero();
  sightings_.clear();
  ROS_INFO_NAMED(kLogger, "description: %zu objects, %zu colour classes; map reset",
                 desc.objects.size(), classes_.size());
}

void VisionNode::onGrip(const euroc_msgs::GripState::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  grip_ = *msg;
}

bool VisionNode::lookup(const std::string& target, const std::string& source,
                        const ros::Time& stamp, Eigen::Isometry3d* T, std::string* why) {
  try {
    geometry_msgs::TransformStamped t;
    if (tf_buffer_.canTransform(target, source, stamp, ros::Duration(1.0)))
      t = tf_buffer_.lookupTransform(target, source, stamp);
    else
      t = tf_buffer_.lookupTransform(target, source, ros::Time(0));
    *T = tf2::transformToEigen(t);
    return true;
  } catch (const tf2::TransformException& e) {
    *why = "tf " + target + " <- " + source + ": " + e.what();
    return false;
  }
}

void VisionNode::updateRobotModel() {
  std::string text;
  if (!nh_.getParam("/robot_description", text) || text == robot_description_) return;
  urdf::Model model;
  if (!model.initString(text)) {
    ROS_WARN_NAMED(kLogger, "cannot parse /robot_description; no robot self-filter");
    return;
  }
  std::vector<LinkPrimitive> links;
  for (const auto& kv : model.links_) {
    for (const auto& c : kv.second->collision_array) {
      if (!c || !c->geometry) continue;
      bool ok = false;
      Primitive p = fromUrdf(*c->geometry, c->origin, &ok);
      if (ok) links.push_back({kv.first, p});
    }
  }
  robot_description_ = text;
  robot_links_ = links;
  ROS_INFO_NAMED(kLogger, "robot self-filter: %zu primitives", links.size());
}

std::vector<Primitive> VisionNode::robotPrimitives(const ros::Time& stamp) {
  std::vector<Primitive> out;
  std::map<std::string, Eigen::Isometry3d> cache;
  for (const auto& lp : robot_links_) {
    auto it = cache.find(lp.link);
    if (it == cache.end()) {
      Eigen::Isometry3d T;
      std::string why;
      if (!lookup(world_frame_, lp.link, stamp, &T, &why)) continue;
      it = cache.emplace(lp.link, T).first;
    }
    Primitive p = lp.local;
    p.pose = it->second * lp.local.pose;
    out.push_back(p);
  }
  return out;
}

std::vector<Primitive> VisionNode::heldPrimitives(const ros::Time& stamp) {
  std::vector<Primitive> out;
  euroc_msgs::GripState grip;
  ObjectSpec obj;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    grip = grip_;
    if (grip.state != euroc_msgs::GripState::GRIPPED) return out;
    auto it = description_.objects.find(grip.object_name);
    if (it == description_.objects.end()) return out;
    obj = it->second;
  }
  Eigen::Isometry3d T_world_tcp;
  std::string why;
  if (!lookup(world_frame_, "tcp", stamp, &T_world_tcp, &why)) {
    ROS_WARN_THROTTLE_NAMED(5.0, kLogger, "held object not filtered: %s", why.c_str());
    return out;
  }
  Eigen::Isometry3d T_tcp_obj;
  tf2::fromMsg(grip.object_in_tcp, T_tcp_obj);
  for (const auto& s : obj.shapes) {
    Primitive p;
    p.type = s.type;
    p.size = s.size;
    p.radius = s.radius;
    p.length = s.length;
    p.pose = T_world_tcp * T_tcp_obj * s.pose;
    out.push_back(p);
  }
  return out;
}

namespace {

// The frames of a camera pair that arrive while grab waits (newer than its start).
struct Inbox {
  std::mutex m;
  std::vector<sensor_msgs::Image::ConstPtr> depth, rgb;
  sensor_msgs::CameraInfo::ConstPtr depth_info, rgb_info;
  int received = 0;  // depth frames
};

// The subscriptions that fill the inbox from the depth camera `d` and the colour camera `c`
// (images and camera_info), keeping the last 4 `keep` images of each.
std::vector<ros::Subscriber> subscribeInbox(ros::NodeHandle& nh, const std::string& d,
                                            const std::string& c, const ros::Time& start,
                                            size_t keep, const std::shared_ptr<Inbox>& inbox) {
  auto newer = [start](const std_msgs::Header& h) { return h.stamp > start; };
  std::vector<ros::Subscriber> subs;
  subs.push_back(nh.subscribe<sensor_msgs::Image>(
      d, 2, [inbox, newer, keep](const sensor_msgs::Image::ConstPtr& m) {
        std::lock_guard<std::mutex> l(inbox->m);
        if (!newer(m->header)) return;
        ++inbox->received;
        inbox->depth.push_back(m);
        if (inbox->depth.size() > 4 * keep) inbox->depth.erase(inbox->depth.begin());
      }));
  subs.push_back(nh.subscribe<sensor_msgs::Image>(
      c, 2, [inbox, newer, keep](const sensor_msgs::Image::ConstPtr& m) {
        std::lock_guard<std::mutex> l(inbox->m);
        if (!newer(m->header)) return;
        inbox->rgb.push_back(m);
        if (inbox->rgb.size() > 4 * keep) inbox->rgb.erase(inbox->rgb.begin());
      }));
  subs.push_back(nh.subscribe<sensor_msgs::CameraInfo>(
      d + "/camera_info", 1, [inbox](const sensor_msgs::CameraInfo::ConstPtr& m) {
        std::lock_guard<std::mutex> l(inbox->m);
        inbox->depth_info = m;
      }));
  subs.push_back(nh.subscribe<sensor_msgs::CameraInfo>(
      c + "/camera_info", 1, [inbox](const sensor_msgs::CameraInfo::ConstPtr& m) {
        std::lock_guard<std::mutex> l(inbox->m);
        inbox->rgb_info = m;
      }));
  return subs;
}

// Why grab found no window of frames in time.
std::string grabFailure(const SensorConfig& sensor, int frames, const GrabWindow& g,
                        const Inbox& inbox, double still_translation, double still_rotation) {
  std::ostringstream os;
  if (g.rejected) {
    os << sensor.depth_camera << " kept moving during the capture (" << g.moved * 1000.0 << " mm, "
       << g.turned * 180.0 / M_PI << " deg over the last " << frames << " frames; tolerance "
       << still_translation * 1000.0 << " mm, " << still_rotation * 180.0 / M_PI << " deg)";
  } else {
    os << "no frames from " << sensor.depth_camera << "/" << sensor.rgb_camera << " in time ("
       << inbox.depth.size() << "/" << frames << " depth, " << inbox.rgb.size() << " colour, "
       << (inbox.depth_info ? 1 : 0) << (inbox.rgb_info ? 1 : 0) << " camera_info)";
  }
  return os.str();
}

// The window's frames and camera models as the core's images; false + why when a message
// does not convert.
bool toFrames(const GrabWindow& g, const Inbox& inbox, std::vector<DepthImage>* depth,
              RgbImage* rgb, Intrinsics* k_depth, Intrinsics* k_rgb, ros::Time* stamp,
              std::string* why) {
  depth->clear();
  for (const auto& m : g.depth) {
    DepthImage img;
    if (!toDepth(*m, &img, why)) return false;
    depth->push_back(img);
  }
  if (!toRgb(*g.colour, rgb, why)) return false;
  *k_depth = toIntrinsics(*inbox.depth_info);
  *k_rgb = toIntrinsics(*inbox.rgb_info);
  if (!k_depth->valid() || !k_rgb->valid()) return (*why = "invalid camera_info", false);
  *stamp = g.depth.back()->header.stamp;
  return true;
}

}  // namespace

bool VisionNode::motionOver(const std::string& optical, const ros::Time& last,
                            const std::vector<ros::Time>& stamps, double* moved, double* turned) {
  // The depth camera's pose at a stamp; false while tf has not reached it yet.
  auto poseAt = [this, &optical](const ros::Time& t, Eigen::Isometry3d* T) {
    try {
      if (!tf_buffer_.canTransform(world_frame_, optical, t)) return false;
      *T = tf2::transformToEigen(tf_buffer_.lookupTransform(world_frame_, optical, t));
      return true;
    } catch (const tf2::TransformException&) {
      return false;
    }
  };
  Eigen::Isometry3d T_last;
  if (!poseAt(last, &T_last)) return false;
  for (const ros::Time& t : stamps) {
    Eigen::Isometry3d T;
    if (!poseAt(t, &T)) return false;
    *moved = std::max(*moved, (T.translation() - T_last.translation()).norm());
    *turned =
        std::max(*turned, Eigen::AngleAxisd(T_last.linear().transpose() * T.linear()).angle());
  }
  return true;
}

bool VisionNode::stillWindow(const std::vector<sensor_msgs::Image::ConstPtr>& dq,
                             const std::vector<sensor_msgs::Image::ConstPtr>& cq, int received,
                             int frames, const std::string& optical, GrabWindow* g) {
  const bool check_still = still_translation_ > 0.0 && still_rotation_ > 0.0;
  for (int end = static_cast<int>(dq.size()); !cq.empty() && end >= frames; --end) {
    std::vector<sensor_msgs::Image::ConstPtr> w(dq.begin() + (end - frames), dq.begin() + end);
    const ros::Time first = w.front()->header.stamp, last = w.back()->header.stamp;
    // The colour frame nearest to the window's last depth frame, not before the window.
    sensor_msgs::Image::ConstPtr col;
    for (const auto& m : cq)
      if (m->header.stamp >= first && (!col || std::abs((m->header.stamp - last).toSec()) <
                                                   std::abs((col->header.stamp - last).toSec())))
        col = m;
    if (!col) continue;
    g->depth = w;
    g->colour = col;
    g->before = received - static_cast<int>(dq.size()) + (end - frames);
    if (!check_still) return true;
    // Still: the depth camera's pose at every frame of the window and at the colour frame
    // within the tolerances of its pose at the last frame (tf interpolates; no
    // extrapolation past what it has received).
    std::vector<ros::Time> stamps;
    for (const auto& m : w) stamps.push_back(m->header.stamp);
    stamps.push_back(col->header.stamp);
    double dmax = 0.0, amax = 0.0;
    const bool known = motionOver(optical, last, stamps, &dmax, &amax);
    g->unchecked = !known;
    if (!known) continue;  // tf not there yet: an older window
    if (dmax <= still_translation_ && amax <= still_rotation_) return true;
    g->rejected = true;
    g->moved = dmax;
    g->turned = amax;
    return false;  // the newest checkable window decides; wait for newer frames
  }
  return false;
}

bool VisionNode::grab(const SensorConfig& sensor, int frames, double timeout,
                      std::vector<DepthImage>* depth, RgbImage* rgb, Intrinsics* k_depth,
                      Intrinsics* k_rgb, ros::Time* stamp, GrabReport* report, std::string* why) {
  auto inbox = std::make_shared<Inbox>();
  const ros::Time start = ros::Time::now();
  // Frames older than these many are of no use (a window slides over the stream).
  const size_t keep = static_cast<size_t>(frames) + 2;
  std::vector<ros::Subscriber> subs =
      subscribeInbox(nh_, camera_prefix_ + "/" + sensor.depth_camera,
                     camera_prefix_ + "/" + sensor.rgb_camera, start, keep, inbox);
  const std::string optical = sensor.depth_camera + "_optical";
  GrabWindow g;
  const auto wall_start = std::chrono::steady_clock::now();
  bool done = false;
  while (ros::ok()) {
    std::vector<sensor_msgs::Image::ConstPtr> dq, cq;
    bool infos = false;
    int received = 0;
    {
      std::lock_guard<std::mutex> l(inbox->m);
      dq = inbox->depth;
      cq = inbox->rgb;
      infos = inbox->depth_info && inbox->rgb_info;
      received = inbox->received;
    }
    if (infos && stillWindow(dq, cq, received, frames, optical, &g)) {
      done = true;
      break;
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    if ((ros::Time::now() - start).toSec() > timeout || wall > wall_timeout_) break;
    ros::WallDuration(0.005).sleep();
  }
  for (auto& s : subs) s.shutdown();
  std::lock_guard<std::mutex> l(inbox->m);
  report->dropped_frames = done && g.rejected ? std::max(0, g.before) : 0;
  report->moved = g.moved;
  report->turned = g.turned;
  if (!done && g.unchecked && static_cast<int>(g.depth.size()) == frames && g.colour) {
    // Frames enough, but tf never covered their stamps: take them as before (tf at the
    // nearest time it has), and say so.
    ROS_WARN_NAMED(kLogger, "capture %s: tf does not reach the frames' stamps; motion unchecked",
                   sensor.depth_camera.c_str());
    done = true;
  }
  if (!done) {
    *why = grabFailure(sensor, frames, g, *inbox, still_translation_, still_rotation_);
    return false;
  }
  return toFrames(g, *inbox, depth, rgb, k_depth, k_rgb, stamp, why);
}

bool VisionNode::viewPoses(const SensorConfig& sensor, const ros::Time& stamp, ViewInput* in,
                           TcpAtView* tcp, std::string* why) {
  if (!lookup(world_frame_, sensor.depth_camera + "_optical", stamp, &in->T_world_depth, why) ||
      !lookup(sensor.rgb_camera + "_optical", sensor.depth_camera + "_optical", stamp,
              &in->T_rgb_depth, why))
    return false;
  if (!sensor.mount_offset) return true;
  // The TCP cameras' mount offset, once known, is taken out of the view (in the TCP frame).
  std::string tcp_why;
  tcp->have = lookup(world_frame_, "tcp", stamp, &tcp->T_world_tcp, &tcp_why);
  std::lock_guard<std::mutex> lock(mutex_);
  if (tcp->have && mount_offset_known_) {
    tcp->applied_offset = mount_offset_;
    in->T_world_depth = tcp->T_world_tcp * Eigen::Translation3d(-tcp->applied_offset) *
                        tcp->T_world_tcp.inverse() * in->T_world_depth;
  }
  return true;
}

void VisionNode::viewContext(const std::string& sensor, const ros::Time& stamp, ViewInput* in) {
  updateRobotModel();
  in->robot = robotPrimitives(stamp);
  in->held = heldPrimitives(stamp);
  std::string held_hex;  // the held object's colour
  {
    std::lock_guard<std::mutex> lock(mutex_);
    in->table_size_x = description_.table_size_x;
    in->table_size_y = description_.table_size_y;
    in->classes = classes_;
    auto ci = corrections_.find(sensor);
    if (ci != corrections_.end()) in->prior = ci->second;
    auto it = description_.objects.find(grip_.object_name);
    if (grip_.state == euroc_msgs::GripState::GRIPPED && it != description_.objects.end())
      held_hex = it->second.color_hex;
    in->map_bounds = Eigen::AlignedBox3d(map_->config().min, map_->config().max);
    in->map_resolution = map_->config().resolution;
  }
  if (in->held.empty() || !(view_settings_.held_colour_margin >= 0.0)) return;
  auto ci = in->classes.find(held_hex);
  Eigen::Isometry3d T_tcp;
  std::string tcp_why;
  if (ci != in->classes.end() && lookup(world_frame_, "tcp", stamp, &T_tcp, &tcp_why)) {
    in->held_colour = true;
    in->held_class = ci->second;
    in->tcp = T_tcp.translation();
  }
}

void VisionNode::storeView(const euroc_msgs::VisionCapture::Request& req,
                           const SensorConfig& sensor, const ViewInput& in,
                           const ProcessedView& view, const ros::Time& stamp, const TcpAtView& tcp,
                           SensorCloud* published, size_t* stale,
                           std::chrono::steady_clock::time_point* t_map) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (view.corrected) corrections_[req.sensor] = view.correction;
  if (req.update_map) insertView(view, in.robot, in.held, view_settings_, map_.get());
  *t_map = std::chrono::steady_clock::now();
  SensorCloud& sc = clouds_[req.sensor];
  mergeView(view, in.prior, req.clear_previous, sensor, &sc.cloud, stale);
  sc.viewpoint = view.origin;
  // The table as this view saw it: what the objects rest on (locate's support plane).
  sc.support = view.plane.fitted ? view.plane.coefficients : Eigen::Vector4d::Zero();
  sc.stamp = stamp;
  sc.views = req.clear_previous ? 1 : sc.views + 1;
  sc.noise = sc.views == 1 ? view.noise : std::max(sc.noise, view.noise);
  sc.have_tcp = tcp.have;
  sc.T_world_tcp = tcp.T_world_tcp;
  sc.applied_offset = tcp.applied_offset;
  last_sensor_ = req.sensor;
  *published = sc;
}

bool VisionNode::onCapture(euroc_msgs::VisionCapture::Request& req,
                           euroc_msgs::VisionCapture::Response& res) {
  // Wall-clock phases of the capture for the log line at the end.
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t_start = Clock::now();
  const auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  res.success = false;
  auto it = sensors_.find(req.sensor);
  if (it == sensors_.end()) {
    res.error_message = "unknown sensor '" + req.sensor + "' (expected 'scene' or 'tcp')";
    return true;
  }
  if (!(req.timeout >= 0.0) || req.frames > 50) {
    res.error_message = "timeout must be >= 0 and frames <= 50";
    return true;
  }
  {
    // Without it there is nothing to filter, split or map by (and before a scene no
    // camera sends: the capture would wait for wall_timeout to say so).
    std::lock_guard<std::mutex> lock(mutex_);
    if (!have_description_) {
      res.error_message = "no task description received on /euroc/description yet";
      return true;
    }
  }
  std::lock_guard<std::mutex> capture_lock(capture_mutex_);
  const SensorConfig& sensor = it->second;
  const int frames = req.frames ? static_cast<int>(req.frames) : sensor.frames;
  const double timeout = req.timeout > 0.0 ? req.timeout : frame_timeout_;
  ViewInput in;
  ros::Time stamp;
  std::string why;
  GrabReport grabbed;
  if (!grab(sensor, frames, timeout, &in.depth, &in.rgb, &in.k_depth, &in.k_rgb, &stamp, &grabbed,
            &why)) {
    res.error_message = why;
    ROS_WARN_NAMED(kLogger, "capture %s failed: %s", req.sensor.c_str(), why.c_str());
    return true;
  }
  const Clock::time_point t_frames = Clock::now();
  if (grabbed.dropped_frames > 0)
    ROS_WARN_NAMED(kLogger,
                   "capture %s: the camera moved (%.1f mm, %.2f deg within %d frames): dropped "
                   "%d frames until it was still",
                   req.sensor.c_str(), grabbed.moved * 1000.0, grabbed.turned * 180.0 / M_PI,
                   frames, grabbed.dropped_frames);
  TcpAtView tcp;
  if (!viewPoses(sensor, stamp, &in, &tcp, &why)) {
    res.error_message = why;
    return true;
  }
  in.refit_correction = req.refit_correction;
  viewContext(req.sensor, stamp, &in);
  const ProcessedView view = processView(in, sensor, view_settings_);
  if (tooNoisy(view, sensor, &why)) {
    res.error_message = why;
    ROS_WARN_NAMED(kLogger, "capture %s refused: %s", req.sensor.c_str(), why.c_str());
    return true;
  }
  const Clock::time_point t_cloud = Clock::now();
  SensorCloud published;
  size_t stale = 0;
  Clock::time_point t_map;
  storeView(req, sensor, in, view, stamp, tcp, &published, &stale, &t_map);
  res.cloud_size = static_cast<uint32_t>(published.cloud->size());
  const Clock::time_point t_objects = Clock::now();
  if (req.update_map) res.map_stamp = publishMap(stamp);
  publishCloud(published);
  const Clock::time_point t_end = Clock::now();
  res.point_count = static_cast<uint32_t>(view.objects->size());
  for (const auto& kv : view.counts)
    res.color_counts.push_back(kv.first + ":" + std::to_string(kv.second));
  res.success = true;
  // frames: waiting for still frames (grab); cloud: the cloud, its correction and filters,
  // the rays, the object view; map: insert and the robot's boxes cleared; objects: the merge
  // into the sensor's object cloud; publish: map (OctoMap + VoxelGrid) and cloud messages.
  ROS_INFO_NAMED(kLogger,
                 "capture %s: %zu points, %zu coloured, table %s (%zu, noise %.1f mm), %zu robot "
                 "prims (%zu points), %zu points of the held object's colour dropped, %zu stale "
                 "object points dropped; view correction %s; wall %.3f s: "
                 "frames %.3f, cloud %.3f, map %.3f, objects %.3f, publish %.3f",
                 req.sensor.c_str(), view.cloud->size(), view.objects->size(),
                 view.plane.fitted ? "fitted" : "nominal", view.table_points, view.noise * 1000.0,
                 in.robot.size(), view.robot_points, view.held_colour_removed, stale,
                 view.correction_note.c_str(), seconds(t_start, t_end), seconds(t_start, t_frames),
                 seconds(t_frames, t_cloud), seconds(t_cloud, t_map), seconds(t_map, t_objects),
                 seconds(t_objects, t_end));
  return true;
}

namespace {

void fillSymmetries(const Symmetries& sym, euroc_msgs::ObjectPose* object) {
  for (const auto& q : sym.discrete) {
    geometry_msgs::Quaternion m;
    m.x = q.x();
    m.y = q.y();
    m.z = q.z();
    m.w = q.w();
    object->discrete_symmetries.push_back(m);
  }
  object->continuous_symmetry_axis.x = sym.continuous_axis.x();
  object->continuous_symmetry_axis.y = sym.continuous_axis.y();
  object->continuous_symmetry_axis.z = sym.continuous_axis.z();
}

void fillLocateResponse(const LocateResult& r, const LocateParams& lp, size_t colour_points,
                        const SensorCloud& sc, euroc_msgs::LocateObject::Response* res) {
  res->inlier_threshold = lp.decision_threshold;
  res->object.status = static_cast<uint8_t>(r.status);
  res->object.point_count = static_cast<uint32_t>(r.status ? r.point_count : 0);
  res->object.fitness = r.status ? r.fitness : 0.0;  // NOT_FOUND: in `message`
  res->inlier_ratio = r.inlier_ratio;
  res->rmse = r.rmse;
  res->candidates = static_cast<uint32_t>(r.candidates);
  res->colour_points = static_cast<uint32_t>(colour_points);
  if (r.candidates > 0) {
    res->cluster_centre.x = r.cluster_centre.x();
    res->cluster_centre.y = r.cluster_centre.y();
    res->cluster_centre.z = r.cluster_centre.z();
  }
  res->message = r.message;
  res->upright_on_table = r.rested;
  for (int i = 0; i < 4; ++i) res->table_plane[i] = sc.support(i);
}

}  // namespace

bool VisionNode::locateTarget(const euroc_msgs::LocateObject::Request& req, LocateTarget* t,
                              std::string* error) {
  t->sensor = req.sensor;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_description_)
    return (*error = "no task description received on /euroc/description yet", false);
  auto it = description_.objects.find(req.object_name);
  if (it == description_.objects.end())
    return (*error = "unknown object '" + req.object_name + "'", false);
  t->obj = it->second;
  auto ci = classes_.find(t->obj.color_hex);
  if (ci == classes_.end())
    return (*error = "object '" + t->obj.name + "' has no colour class (grey?)", false);
  t->cls = ci->second;
  t->sym = symmetries_[t->obj.name];
  if (t->sensor.empty()) t->sensor = last_sensor_;
  if (sensors_.count(t->sensor) == 0)
    return (
        *error = t->sensor.empty() ? "nothing captured yet" : "unknown sensor '" + t->sensor + "'",
        false);
  auto si = clouds_.find(t->sensor);
  if (si != clouds_.end()) t->sc = si->second;
  return true;
}

std::string VisionNode::recordMountSighting(const std::string& object, const SensorConfig& scfg,
                                            const SensorCloud& sc, const LocateResult& r) {
  // The estimate as it would be without the offset taken out; with earlier sightings of
  // the same object from TCP poses turned against this one, the offset follows (from all
  // the objects' sightings: a half turn about the vertical tells the TCP's x and y, a
  // tilt the part along the look).
  const Eigen::Vector3d raw = r.pose.translation() + sc.T_world_tcp.linear() * sc.applied_offset;
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<MountSighting>& seen = sightings_[object];
  // An object found elsewhere than before (moved, or another one): its sightings restart.
  if (!seen.empty() &&
      (seen.back().object - raw).norm() > 2 * scfg.mount_offset_max + scfg.mount_offset_moved)
    seen.clear();
  seen.push_back({sc.T_world_tcp, raw});
  std::vector<std::vector<MountSighting>> groups;
  size_t views = 0;
  for (const auto& kv : sightings_)
    if (kv.second.size() > 1) {
      groups.push_back(kv.second);
      views += kv.second.size();
    }
  Eigen::Vector3d offset;
  int observable = 0;
  if (!(seen.size() > 1 && estimateMountOffset(groups, scfg.mount_offset_min_turn,
                                               scfg.mount_offset_max, &offset, &observable)))
    return "";
  mount_offset_ = offset;
  mount_offset_known_ = true;
  std::ostringstream os;
  os.precision(3);
  os << "; TCP camera mount offset from " << views << " views (" << observable << " directions): ("
     << offset.x() * 1000.0 << ", " << offset.y() * 1000.0 << ", " << offset.z() * 1000.0 << ") mm";
  return os.str();
}

bool VisionNode::onLocate(euroc_msgs::LocateObject::Request& req,
                          euroc_msgs::LocateObject::Response& res) {
  const auto t0 = std::chrono::steady_clock::now();
  res.object.name = req.object_name;
  res.object.status = euroc_msgs::ObjectPose::NOT_FOUND;
  res.object.pose.pose.orientation.w = 1.0;
  LocateTarget t;
  if (!locateTarget(req, &t, &res.error_message)) return true;
  fillSymmetries(t.sym, &res.object);
  res.object.pose.header.frame_id = world_frame_;
  res.object.pose.header.stamp = t.sc.stamp;

  if (req.exclude_centres.size() != req.exclude_radii.size()) {
    res.error_message = "exclude_centres and exclude_radii differ in length (" +
                        std::to_string(req.exclude_centres.size()) + " and " +
                        std::to_string(req.exclude_radii.size()) + ")";
    return true;
  }
  for (size_t i = 0; i < req.exclude_radii.size(); ++i) {
    const auto& c = req.exclude_centres[i];
    const double r = req.exclude_radii[i];
    if (!std::isfinite(c.x + c.y + c.z) || !(r >= 0.0 && r <= kMaxExcludeRadius)) {
      res.error_message = "exclude " + std::to_string(i) +
                          ": the centre must be finite and the radius within 0..1 m";
      return true;
    }
  }
  CloudRGB::Ptr colour(new CloudRGB);
  for (const auto& p : *t.sc.cloud)
    if (inColorClass(t.cls, p.r, p.g, p.b)) colour->push_back(p);
  size_t excluded = colour->size();
  for (size_t i = 0; i < req.exclude_radii.size(); ++i) {
    const auto& c = req.exclude_centres[i];
    colour = removeColourNear(*colour, t.cls, Eigen::Vector3d(c.x, c.y, c.z), req.exclude_radii[i]);
  }
  excluded -= colour->size();
  const SensorConfig& scfg = sensors_.at(t.sensor);
  const LocateParams lp = viewLocateParams(scfg, t.sc.noise, t.sc.support);
  LocateResult r = locateObject(*colour, t.obj, t.sc.viewpoint, lp);
  if (excluded > 0)
    r.message += (r.message.empty() ? "" : "; ") + std::to_string(excluded) +
                 " points in the excluded spheres left out";
  fillLocateResponse(r, lp, colour->size(), t.sc, &res);
  if (scfg.mount_offset && r.status == LocateResult::FOUND && t.sc.views == 1 && t.sc.have_tcp)
    res.message += recordMountSighting(t.obj.name, scfg, t.sc, r);
  if (r.status != LocateResult::NOT_FOUND) {
    res.object.pose.pose = toPoseMsg(r.pose);
    publishLocated(t.obj.name, r.pose, t.obj, t.sc.stamp, t.obj.rgb);
  }
  res.duration = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string upright = r.rested              ? ", upright on the table"
                              : r.rest_note.empty() ? ""
                                                    : ", not upright: " + r.rest_note;
  ROS_INFO_NAMED(kLogger,
                 "locate %s (%s, %zu colour points): status %d, inliers %.2f (within %.1f mm)%s, "
                 "%.3f s %s",
                 t.obj.name.c_str(), t.sensor.c_str(), colour->size(), r.status, r.inlier_ratio,
                 lp.decision_threshold * 1000.0, upright.c_str(), res.duration, r.message.c_str());
  return true;
}

bool VisionNode::boxInWorld(const geometry_msgs::PoseStamped& center,
                            const geometry_msgs::Vector3& s, Eigen::Isometry3d* T_box,
                            std::string* why) {
  if (!(s.x > 0.0 && s.y > 0.0 && s.z > 0.0) || !std::isfinite(s.x + s.y + s.z)) {
    *why = "size must be three finite values > 0";
    return false;
  }
  tf2::fromMsg(center.pose, *T_box);
  const auto& q = center.pose.orientation;
  const double qn = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (!(std::abs(qn - 1.0) < 1e-3) || !T_box->matrix().allFinite()) {
    *why = "center.pose must be finite with a unit quaternion";
    return false;
  }
  const std::string frame = center.header.frame_id.empty() ? world_frame_ : center.header.frame_id;
  if (frame != world_frame_) {
    Eigen::Isometry3d T;
    if (!lookup(world_frame_, frame, ros::Time(0), &T, why)) return false;
    *T_box = T * *T_box;
  }
  return true;
}

bool VisionNode::onClearBox(euroc_msgs::ClearMapBox::Request& req,
                            euroc_msgs::ClearMapBox::Response& res) {
  const auto& s = req.size;
  Eigen::Isometry3d T_box;
  if (!boxInWorld(req.center, s, &T_box, &res.error_message)) return true;
  size_t removed = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    res.cleared_cells =
        static_cast<uint32_t>(map_->clearBox(T_box, Eigen::Vector3d(s.x, s.y, s.z)));
    // The object cloud points in the box go too: what lay there is about to be moved.
    Primitive box;
    box.type = Shape::BOX;
    box.pose = T_box;
    box.size = Eigen::Vector3d(s.x, s.y, s.z);
    for (auto& kv : clouds_) {
      CloudRGB inside;
      kv.second.cloud = removeInside(*kv.second.cloud, {box}, 0.0, &inside);
      removed += inside.size();
    }
  }
  ROS_INFO_NAMED(kLogger, "clear_box: %u cells, %zu object points", res.cleared_cells, removed);
  res.map_stamp = publishMap(ros::Time::now());
  return true;
}

bool VisionNode::onFillBoxes(euroc_msgs::FillMapBoxes::Request& req,
                             euroc_msgs::FillMapBoxes::Response& res) {
  if (req.centers.size() != req.sizes.size() || req.centers.empty()) {
    res.error_message = "centers and sizes: one of each per box, at least one box (got " +
                        std::to_string(req.centers.size()) + " and " +
                        std::to_string(req.sizes.size()) + ")";
    return true;
  }
  std::vector<Eigen::Isometry3d> poses(req.centers.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    std::string why;
    if (!boxInWorld(req.centers[k], req.sizes[k], &poses[k], &why)) {
      res.error_message = "box " + std::to_string(k) + ": " + why;
      return true;
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    size_t filled = 0;
    for (size_t k = 0; k < poses.size(); ++k) {
      const auto& s = req.sizes[k];
      filled += map_->fillBox(poses[k], Eigen::Vector3d(s.x, s.y, s.z));
    }
    res.filled_cells = static_cast<uint32_t>(filled);
  }
  ROS_INFO_NAMED(kLogger, "fill_boxes: %zu boxes, %u cells", poses.size(), res.filled_cells);
  res.map_stamp = publishMap(ros::Time::now());
  return true;
}

bool VisionNode::onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    map_.reset(new OccupancyMap(map_->config()));
    clouds_.clear();
    corrections_.clear();
    last_sensor_.clear();
  }
  publishMap(ros::Time::now());
  res.success = true;
  res.message = "map and object clouds cleared";
  return true;
}

ros::Time VisionNode::publishMap(const ros::Time& stamp) {
  euroc_msgs::Octomap om;
  euroc_msgs::VoxelGrid vg;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    om.header.frame_id = world_frame_;
    // a motion goal waits for a map by its stamp: no two maps may share one
    om.header.stamp = stamp > last_map_stamp_ ? stamp : last_map_stamp_ + ros::Duration(0, 1000);
    last_map_stamp_ = om.header.stamp;
    om.binary = true;
    om.id = "OcTree";
    om.resolution = map_->config().resolution;
    map_->binaryData(&om.data);  // straight into the message (no string copies)
    Eigen::Vector3d origin;
    std::array<uint32_t, 3> dims;
    map_->toVoxelGrid(&origin, &dims, &vg.data);
    vg.header = om.header;
    vg.origin.x = origin.x();
    vg.origin.y = origin.y();
    vg.origin.z = origin.z();
    vg.resolution = map_->config().resolution;
    vg.size_x = dims[0];
    vg.size_y = dims[1];
    vg.size_z = dims[2];
  }
  octomap_pub_.publish(om);
  voxels_pub_.publish(vg);
  map_cells_pub_.publish(mapCellsMarkers(vg));
  return om.header.stamp;
}

// The occupied cells above the table top as one cube list, for RViz (the table's own
// layer, occupied from the start, would hide everything on it).
visualization_msgs::MarkerArray VisionNode::mapCellsMarkers(const euroc_msgs::VoxelGrid& vg) {
  visualization_msgs::Marker m;
  m.header = vg.header;
  m.ns = "map_cells";
  m.type = visualization_msgs::Marker::CUBE_LIST;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = vg.resolution;
  m.color.r = 0.45f;
  m.color.g = 0.55f;
  m.color.b = 0.75f;
  m.color.a = 0.5f;
  const double r = vg.resolution;
  for (uint32_t iz = 0; iz < vg.size_z; ++iz) {
    const double z = vg.origin.z + (iz + 0.5) * r;
    if (z < r) continue;
    for (uint32_t iy = 0; iy < vg.size_y; ++iy) {
      for (uint32_t ix = 0; ix < vg.size_x; ++ix) {
        if (vg.data[ix + vg.size_x * (iy + vg.size_y * iz)] != euroc_msgs::VoxelGrid::OCCUPIED)
          continue;
        geometry_msgs::Point c;
        c.x = vg.origin.x + (ix + 0.5) * r;
        c.y = vg.origin.y + (iy + 0.5) * r;
        c.z = z;
        m.points.push_back(c);
      }
    }
  }
  visualization_msgs::MarkerArray out;
  out.markers.push_back(m);
  return out;
}

void VisionNode::publishCloud(const SensorCloud& sc) {
  sensor_msgs::PointCloud2 msg;
  pcl::toROSMsg(*sc.cloud, msg);
  msg.header.frame_id = world_frame_;
  msg.header.stamp = sc.stamp;
  cloud_pub_.publish(msg);
}

void VisionNode::publishLocated(const std::string& name, const Eigen::Isometry3d& pose,
                                const ObjectSpec& obj, const ros::Time& stamp,
                                const std::array<uint8_t, 3>& rgb) {
  CloudN::Ptr model = modelCloud(obj.shapes, 0.005);
  CloudRGB world;
  for (const auto& m : *model) {
    const Eigen::Vector3d p = pose * Eigen::Vector3d(m.x, m.y, m.z);
    PointRGB q;
    q.x = static_cast<float>(p.x());
    q.y = static_cast<float>(p.y());
    q.z = static_cast<float>(p.z());
    q.r = rgb[0];
    q.g = rgb[1];
    q.b = rgb[2];
    world.push_back(q);
  }
  sensor_msgs::PointCloud2 msg;
  pcl::toROSMsg(world, msg);
  msg.header.frame_id = world_frame_;
  msg.header.stamp = stamp;
  located_pub_.publish(msg);

  visualization_msgs::MarkerArray markers;
  for (size_t i = 0; i < obj.shapes.size(); ++i) {
    const Shape& s = obj.shapes[i];
    visualization_msgs::Marker m;
    m.header = msg.header;
    m.ns = name;
    m.id = static_cast<int>(i);
    m.action = visualization_msgs::Marker::ADD;
    m.type = s.type == Shape::BOX        ? visualization_msgs::Marker::CUBE
             : s.type == Shape::CYLINDER ? visualization_msgs::Marker::CYLINDER
                                         : visualization_msgs::Marker::SPHERE;
    m.pose = toPoseMsg(pose * s.pose);
    if (s.type == Shape::BOX) {
      m.scale.x = s.size.x();
      m.scale.y = s.size.y();
      m.scale.z = s.size.z();
    } else {
      m.scale.x = m.scale.y = 2 * s.radius;
      m.scale.z = s.type == Shape::CYLINDER ? s.length : 2 * s.radius;
    }
    m.color.r = rgb[0] / 255.0f;
    m.color.g = rgb[1] / 255.0f;
    m.color.b = rgb[2] / 255.0f;
    m.color.a = 0.6f;
    markers.markers.push_back(m);
  }
  markers_pub_.publish(markers);
}

}  // namespace euroc_vision
