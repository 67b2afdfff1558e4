cmake_minimum_required(VERSION 3.10)
project(euroc_common C)
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# libeuroc_loopback_bind.so (devel/lib): env.sh preloads it so that a bind() to any address
# binds loopback (src/loopback_bind.c says the rule and why); not linked by anything.
add_library(euroc_loopback_bind SHARED src/loopback_bind.c)
target_link_libraries(euroc_loopback_bind ${CMAKE_DL_LIBS})
target_compile_options(euroc_loopback_bind PRIVATE -Wall -Wextra)
install(TARGETS euroc_loopback_bind LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
