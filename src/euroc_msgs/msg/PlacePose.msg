# Where to let go of a held object, for one grasp. Part of euroc_msgs/Grasp.

# The target: a target zone's name, or the puzzle part's name for the fixture.
string target
# TCP poses in "world": above the place (world z), at release, and after release (back
# along the TCP's -z, the way the open fingers came in).
geometry_msgs/Pose pre_place
geometry_msgs/Pose place
geometry_msgs/Pose retreat
# The object's origin at release (world); it rests release_height lower.
geometry_msgs/Pose object_pose
float64 release_height
# Turn about world z against the held orientation (rad).
float64 yaw
