cmake_minimum_required(VERSION 3.10)
project(euroc_observer)
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()
catkin_install_python(PROGRAMS nodes/joint_state_relay nodes/robot_model
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
