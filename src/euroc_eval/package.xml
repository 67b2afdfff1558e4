<?xml version="1.0"?>
<package format="2">
  <name>euroc_eval</name>
  <version>0.1.0</version>
  <description>Evaluation harness and benchmarks; may watch both the simulator and the framework; nothing imports it.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>euroc_common</exec_depend>
  <exec_depend>euroc_sim</exec_depend>
  <exec_depend>euroc_state_machine</exec_depend>
  <exec_depend>euroc_c2_msgs</exec_depend>
</package>
