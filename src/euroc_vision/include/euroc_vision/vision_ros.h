// The ROS layer of euroc_vision: parameters, topics and services wired to the core.
#pragma once

#include <euroc_msgs/ClearMapBox.h>
#include <euroc_msgs/FillMapBoxes.h>
#include <euroc_msgs/GripState.h>
#include <euroc_msgs/LocateObject.h>
#include <euroc_msgs/VisionCapture.h>
#include <euroc_msgs/VoxelGrid.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "euroc_vision/cloud.h"
#include "euroc_vision/config.h"
#include "euroc_vision/description.h"
#include "euroc_vision/filters.h"
#include "euroc_vision/locate.h"
#include "euroc_vision/occupancy_map.h"
#include "euroc_vision/shapes.h"
#include "euroc_vision/view.h"

namespace euroc_vision {

// Views of one sensor merged since its last clear_previous.
struct SensorCloud {
  CloudRGB::Ptr cloud{new CloudRGB};
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  // The table plane of the latest view (a, b, c, d; (a, b, c) up; zero: not fitted).
  Eigen::Vector4d support = Eigen::Vector4d::Zero();
  ros::Time stamp;
  int views = 0;       // merged since the last clear_previous
  double noise = 0.0;  // m: the largest depth noise (planeNoise) of the merged views
  // With mount_offset: the TCP at the latest view and the offset taken out of it.
  bool have_tcp = false;
  Eigen::Isometry3d T_world_tcp = Eigen::Isometry3d::Identity();
  Eigen::Vector3d applied_offset = Eigen::Vector3d::Zero();
};

// What grab() had to discard: windows of frames during which the camera moved.
struct GrabReport {
  int dropped_frames = 0;            // depth frames received before the still window
  double moved = 0.0, turned = 0.0;  // m, rad: the last discarded window's motion
};

// grab's choice among the frames received so far.
struct GrabWindow {
  std::vector<sensor_msgs::Image::ConstPtr> depth;  // the newest window of frames
  sensor_msgs::Image::ConstPtr colour;              // the colour frame to it
  double moved = 0.0, turned = 0.0;                 // the last rejected window's motion
  bool unchecked = false;  // enough frames, but tf never reached their stamps
  bool rejected = false;   // some window was seen moving
  int before = 0;          // depth frames received before the chosen window
};

// The TCP at a view's stamp (the TCP cameras' mount offset) and the offset taken out.
struct TcpAtView {
  bool have = false;
  Eigen::Isometry3d T_world_tcp = Eigen::Isometry3d::Identity();
  Eigen::Vector3d applied_offset = Eigen::Vector3d::Zero();
};

// What a locate works on: the object, its colour class and symmetries, the sensor and the
// copy of its object cloud.
struct LocateTarget {
  ObjectSpec obj;
  ColorClass cls;
  Symmetries sym;
  std::string sensor;
  SensorCloud sc;
};

// A link collision primitive in its link frame.
struct LinkPrimitive {
  std::string link;
  Primitive local;
};

class VisionNode {
 public:
  // Reads the parameters, defaults from config/vision.yaml; std::runtime_error (naming the
  // file) when the file is missing or malformed or does not name a parameter read.
  VisionNode(ros::NodeHandle nh, ros::NodeHandle pnh);

 private:
  // The parameter `name` of `nh` (pnh_ or a namespace below it) as T; the file's default
  // when it is not set, or set with another type (then with a warning).
  template <typename T>
  T param(const ros::NodeHandle& nh, const std::string& name) const;
  // The file's default of `key` ("scene/leaf") as T; std::runtime_error if it has none.
  template <typename T>
  T fileDefault(const std::string& key) const;
  // The constructor's steps: the node's parameters; one sensor's (~<name>/...); the topics
  // and services.
  void readParams();
  SensorConfig readSensorConfig(const std::string& name, int seed) const;
  void advertise();
  void onDescription(const std_msgs::String::ConstPtr& msg);
  void onGrip(const euroc_msgs::GripState::ConstPtr& msg);
  bool onCapture(euroc_msgs::VisionCapture::Request& req, euroc_msgs::VisionCapture::Response& res);
  bool onLocate(euroc_msgs::LocateObject::Request& req, euroc_msgs::LocateObject::Response& res);
  bool onClearBox(euroc_msgs::ClearMapBox::Request& req, euroc_msgs::ClearMapBox::Response& res);
  bool onFillBoxes(euroc_msgs::FillMapBoxes::Request& req, euroc_msgs::FillMapBoxes::Response& res);
  // A request's box in the world frame; false + why when its size or pose is not valid or
  // its frame has no transform.
  bool boxInWorld(const geometry_msgs::PoseStamped& center, const geometry_msgs::Vector3& size,
                  Eigen::Isometry3d* T_box, std::string* why);
  bool onReset(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);

  // Waits for `frames` consecutive depth frames (and an RGB frame among them) newer than now
  // during which the depth camera was still (tf at each frame's stamp within
  // still_translation / still_rotation of the last one); frames taken while it moved are
  // dropped (counted in `report`). False + why on timeout.
  bool grab(const SensorConfig& sensor, int frames, double timeout, std::vector<DepthImage>* depth,
            RgbImage* rgb, Intrinsics* k_depth, Intrinsics* k_rgb, ros::Time* stamp,
            GrabReport* report, std::string* why);
  // grab's test of the frames received so far (`received` depth frames in all): the newest
  // window of `frames` depth frames with a colour frame in it whose stamps tf has reached,
  // still or not (in `window`); true when it is still (or the motion is not checked).
  bool stillWindow(const std::vector<sensor_msgs::Image::ConstPtr>& depth,
                   const std::vector<sensor_msgs::Image::ConstPtr>& rgb, int received, int frames,
                   const std::string& optical, GrabWindow* window);
  // The depth camera's largest motion (m, rad) over the stamps relative to its pose at
  // `last`; false while tf has not reached one of them.
  bool motionOver(const std::string& optical, const ros::Time& last,
                  const std::vector<ros::Time>& stamps, double* moved, double* turned);
  // onCapture's steps. The view's poses at its stamp (tf, the TCP cameras' mount offset
  // taken out; the TCP then in *tcp); false + why when tf has none.
  bool viewPoses(const SensorConfig& sensor, const ros::Time& stamp, ViewInput* in, TcpAtView* tcp,
                 std::string* why);
  // What the node knows at the view's stamp: the robot and the held object, the table, the
  // colours, the sensor's correction, the map's bounds.
  void viewContext(const std::string& sensor, const ros::Time& stamp, ViewInput* in);
  // The processed view into the map (update_map) and the sensor's object cloud (under the
  // lock); the cloud to publish in *published.
  void storeView(const euroc_msgs::VisionCapture::Request& req, const SensorConfig& sensor,
                 const ViewInput& in, const ProcessedView& view, const ros::Time& stamp,
                 const TcpAtView& tcp, SensorCloud* published, size_t* stale,
                 std::chrono::steady_clock::time_point* t_map);
  // onLocate's steps. What the locate of req needs (under the lock); false + the error.
  bool locateTarget(const euroc_msgs::LocateObject::Request& req, LocateTarget* target,
                    std::string* error);
  // A single-view TCP sighting of the object (found at r, its cloud `sc`) recorded; with
  // earlier ones from turned TCP poses, the mount offset follows: its note for the message.
  std::string recordMountSighting(const std::string& object, const SensorConfig& sensor,
                                  const SensorCloud& sc, const LocateResult& r);
  void updateRobotModel();
  std::vector<Primitive> robotPrimitives(const ros::Time& stamp);
  std::vector<Primitive> heldPrimitives(const ros::Time& stamp);
  bool lookup(const std::string& target, const std::string& source, const ros::Time& stamp,
              Eigen::Isometry3d* T, std::string* why);
  // Publishes the map stamped at `stamp`, or just after the last map's stamp when that is
  // not earlier (stamps unique and increasing); returns the stamp used.
  ros::Time publishMap(const ros::Time& stamp);
  static visualization_msgs::MarkerArray mapCellsMarkers(const euroc_msgs::VoxelGrid& vg);
  void publishCloud(const SensorCloud& sc);
  void publishLocated(const std::string& name, const Eigen::Isometry3d& pose, const ObjectSpec& obj,
                      const ros::Time& stamp, const std::array<uint8_t, 3>& rgb);

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  ros::Subscriber description_sub_, grip_sub_;
  ros::Publisher octomap_pub_, voxels_pub_, cloud_pub_, located_pub_, markers_pub_, map_cells_pub_;
  ros::ServiceServer capture_srv_, locate_srv_, clear_srv_, fill_srv_, reset_srv_;

  // config/vision.yaml: its path and its defaults ("scene/leaf" -> "0.005").
  std::string config_path_;
  ConfigDefaults defaults_;
  // The parameters (set once in the constructor; defaults in config/vision.yaml).
  std::string world_frame_, camera_prefix_;
  double frame_timeout_ = 0.0, wall_timeout_ = 0.0;
  ViewSettings view_settings_;
  // A capture uses frames during which the depth camera moved at most this much (m, rad)
  // relative to its pose at the last frame; <= 0 disables the check.
  double still_translation_ = 0.0, still_rotation_ = 0.0;
  double hue_tolerance_ = 0.0, min_saturation_ = 0.0, min_value_ = 0.0;
  double map_margin_ = 0.0, map_z_min_ = 0.0, map_z_max_ = 0.0, resolution_ = 0.0;
  std::map<std::string, SensorConfig> sensors_;

  std::mutex mutex_;  // guards everything below
  bool have_description_ = false;
  SceneDescription description_;
  std::map<std::string, ColorClass> classes_;
  std::map<std::string, Symmetries> symmetries_;
  euroc_msgs::GripState grip_;
  std::string robot_description_;
  std::vector<LinkPrimitive> robot_links_;
  std::unique_ptr<OccupancyMap> map_;
  ros::Time last_map_stamp_;  // of the last map published
  std::map<std::string, SensorCloud> clouds_;
  // Per sensor: the latest accepted view correction (world <- believed world).
  std::map<std::string, Eigen::Isometry3d> corrections_;
  // The TCP cameras' mount offset (TCP frame) once turned views have told it, and per object
  // its single-view TCP sightings since it last moved: the TCP then and the estimate
  // without offset.
  bool mount_offset_known_ = false;
  Eigen::Vector3d mount_offset_ = Eigen::Vector3d::Zero();
  std::map<std::string, std::vector<MountSighting>> sightings_;
  std::string last_sensor_;
  std::mutex capture_mutex_;  // one capture at a time
};

}  // namespace euroc_vision
