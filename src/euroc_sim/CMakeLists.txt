cmake_minimum_required(VERSION 3.10)
project(euroc_sim)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)
catkin_python_setup()
add_service_files(FILES GetWorldState.srv)
generate_messages(DEPENDENCIES std_msgs)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
# Nodes run from nodes/ with '#!/usr/bin/env python3' (the venv when env.sh is sourced);
# catkin's devel relays would pin /usr/bin/python3, which does not see the venv.
