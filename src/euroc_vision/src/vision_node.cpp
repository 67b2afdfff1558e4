// euroc_vision node: captures, maps and locates on request (see README.md).
#include <ros/ros.h>

#include "euroc_vision/vision_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "euroc_vision");
  ros::NodeHandle nh, pnh("~");
  euroc_vision::VisionNode node(nh, pnh);
  ros::AsyncSpinner spinner(4);
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
