<?xml version="1.0"?>
<package format="2">
  <name>euroc_vision</name>
  <version>0.1.0</version>
  <description>RGB-D vision of the framework: coloured clouds in the world frame, robot and table
    removal, HSV colour split, OctoMap of the obstacles, object poses from the shape description
    (FPFH + SampleConsensusPrerejective + ICP). A ROS-free core library and a thin roscpp node.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>pcl_conversions</depend>
  <depend>pcl_ros</depend>
  <depend>urdf</depend>
  <depend>roslib</depend>
  <depend>euroc_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>libpcl-all-dev</depend>
  <depend>liboctomap-dev</depend>
  <depend>yaml</depend>
  <test_depend>gtest</test_depend>
</package>
