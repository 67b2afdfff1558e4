"""euroc_motion: kinematics, collision checking, planning and execution (ROS-free core)."""
