cmake_minimum_required(VERSION 3.10)
project(euroc_state_machine)
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()
# Nodes run from nodes/ with '#!/usr/bin/env python3' (the venv when env.sh is sourced);
# catkin's devel relays would pin /usr/bin/python3, which does not see the venv.
