cmake_minimum_required(VERSION 3.10)
project(euroc_sim)
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()
catkin_install_python(PROGRAMS nodes/task_selector nodes/interface_node
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
