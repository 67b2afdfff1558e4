# One grasp of an object with the PG70, ranked by euroc_grasping. All poses are TCP poses
# (z approach, y closing line) in "world".

string object_name
# Which candidate ("shape 0 box: close x, approach +z (180 deg twin)") and its family
# ("top", "side", "tilted", "below": the approach direction against straight down).
string label
string family
geometry_msgs/Pose pre_grasp
geometry_msgs/Pose grasp
# Straight up (world z) from the grasp, carrying the object.
geometry_msgs/Pose retreat
# The object's origin in the TCP frame while held (grasp^-1 * object pose).
geometry_msgs/Pose object_in_tcp
# Object width between the fingers, opening on approach, commanded closing width (m),
# and the per-finger force the force law gives at that command (N).
float64 object_width
float64 open_width
float64 close_width
float64 grip_force
# Ranking: score (lower is better) = weights * (contact-centre-to-COM distance,
# approach angle from straight down, clearance deficit); see euroc_grasping/README.md.
float64 score
float64 com_distance
float64 approach_angle
float64 clearance
# Whether reachability was checked (by motion's service or the kinematics) and passed.
bool reachability_checked
# Joint configurations found (9 values: axis_x, axis_y, lwr_joint_1..7; empty if unknown).
float64[] pre_grasp_configuration
float64[] grasp_configuration
# Place poses for the requested target, best first (empty when no target was asked).
PlacePose[] places
