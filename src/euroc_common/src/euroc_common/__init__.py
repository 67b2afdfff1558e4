"""ROS-free helpers for the framework's messages (euroc_msgs), pure numpy."""
