cmake_minimum_required(VERSION 3.10)
project(euroc_vision)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS
  roscpp std_msgs std_srvs sensor_msgs geometry_msgs tf2 tf2_ros tf2_eigen
  pcl_conversions pcl_ros urdf roslib euroc_msgs)
find_package(PCL REQUIRED COMPONENTS common kdtree search filters features registration
  segmentation sample_consensus)
find_package(octomap REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAML REQUIRED yaml-0.1)
find_package(GTest)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES euroc_vision_core
  CATKIN_DEPENDS roscpp std_msgs sensor_msgs geometry_msgs euroc_msgs)

# Debian ships visualization_msgs' .msg files but not its C++ headers: generate them here.
set(VIS_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen_include)
set(VIS_HEADERS)
foreach(m Marker MarkerArray)
  add_custom_command(
    OUTPUT ${VIS_GEN}/visualization_msgs/${m}.h
    COMMAND /usr/bin/python3 /usr/lib/gencpp/gen_cpp.py /usr/share/visualization_msgs/msg/${m}.msg
      -Ivisualization_msgs:/usr/share/visualization_msgs/msg -Istd_msgs:/usr/share/std_msgs/msg
      -Igeometry_msgs:/usr/share/geometry_msgs/msg -p visualization_msgs
      -o ${VIS_GEN}/visualization_msgs -e /usr/share/gencpp
    DEPENDS /usr/share/visualization_msgs/msg/${m}.msg)
  list(APPEND VIS_HEADERS ${VIS_GEN}/visualization_msgs/${m}.h)
endforeach()
add_custom_target(euroc_vision_visualization_msgs DEPENDS ${VIS_HEADERS})

# The ROS-free core.
add_library(euroc_vision_core
  src/config.cpp src/description.cpp src/cloud.cpp src/filters.cpp src/shapes.cpp src/locate.cpp
  src/occupancy_map.cpp src/view.cpp)
target_include_directories(euroc_vision_core PUBLIC include ${PCL_INCLUDE_DIRS}
  ${OCTOMAP_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR} ${YAML_INCLUDE_DIRS})
target_compile_definitions(euroc_vision_core PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(euroc_vision_core ${PCL_LIBRARIES} ${OCTOMAP_LIBRARIES} ${YAML_LIBRARIES})
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(euroc_vision_core OpenMP::OpenMP_CXX)
endif()

# The ROS layer and the node.
add_library(euroc_vision_ros src/vision_ros.cpp)
target_include_directories(euroc_vision_ros PUBLIC include ${catkin_INCLUDE_DIRS} ${VIS_GEN})
target_link_libraries(euroc_vision_ros euroc_vision_core ${catkin_LIBRARIES})
add_dependencies(euroc_vision_ros euroc_vision_visualization_msgs ${catkin_EXPORTED_TARGETS})

add_executable(vision_node src/vision_node.cpp)
target_link_libraries(vision_node euroc_vision_ros)
# The node's locate on clouds saved by the vision benchmark (--dump), without ROS.
add_executable(locate_offline src/locate_offline.cpp)
target_link_libraries(locate_offline euroc_vision_core)
target_compile_definitions(locate_offline PRIVATE
  EUROC_VISION_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/config/vision.yaml")
# The map update on synthetic views, KeySet reference against the dense arrays (no ROS).
add_executable(map_bench test/map_bench.cpp)
target_link_libraries(map_bench euroc_vision_core)

# gtest on the core, as an ordinary target (CATKIN_ENABLE_TESTING is off in our build);
# test/test_gtest.py runs it under pytest.
if(GTest_FOUND)
  add_executable(euroc_vision_gtest test/test_core.cpp test/test_config.cpp test/test_view.cpp
    test/test_icp.cpp)
  target_link_libraries(euroc_vision_gtest euroc_vision_core GTest::gtest_main)
  target_compile_definitions(euroc_vision_gtest PRIVATE
    EUROC_VISION_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/test/data"
    EUROC_VISION_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/config/vision.yaml")
  set_target_properties(euroc_vision_gtest PROPERTIES RUNTIME_OUTPUT_DIRECTORY
    ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

install(TARGETS euroc_vision_core euroc_vision_ros vision_node
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/ DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
