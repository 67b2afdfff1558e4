cmake_minimum_required(VERSION 3.10)
project(euroc_state_machine)
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()
catkin_install_python(PROGRAMS nodes/scene_starter
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
