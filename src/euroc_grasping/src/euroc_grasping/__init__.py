"""Grasp and place poses for the PG70 parallel gripper (ROS-free core)."""
