# What the gripper holds. Published latched by euroc_observer on /euroc_observer/grip on
# every change. While GRIPPED, motion treats the object as part of the robot and vision
# does not map its cells as obstacles.

# State values.
uint8 EMPTY=0
uint8 GRIPPED=1
uint8 LOST=2

# Stamp: simulation time of the change of state; frame_id: "tcp".
std_msgs/Header header
# The gripped (or lost) object, as a key of `objects` in the task description; empty
# when EMPTY.
string object_name
# EMPTY (nothing held), GRIPPED (the external load confirms an object), LOST (an object
# was gripped and the load is gone).
uint8 state
# The object's origin in the TCP frame at the time of the grip (identity when EMPTY).
geometry_msgs/Pose object_in_tcp
# Mass estimated from the external load, kg (0 when unknown or EMPTY).
float64 estimated_mass
