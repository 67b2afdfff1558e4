// euroc_vision node: captures, maps and locates on request (see README.md).
#include <ros/ros.h>

#include <memory>
#include <stdexcept>

#include "euroc_vision/vision_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "euroc_vision");
  ros::NodeHandle nh, pnh("~");
  std::unique_ptr<euroc_vision::VisionNode> node;
  try {
    node.reset(new euroc_vision::VisionNode(nh, pnh));
  } catch (const std::exception& e) {  // config/vision.yaml missing, malformed or incomplete
    ROS_FATAL("euroc_vision: %s", e.what());
    return 1;
  }
  ros::AsyncSpinner spinner(4);
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
