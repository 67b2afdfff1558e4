# A condition that stops a running motion when it holds.
# condition_type: "joint_ext_torque_threshold" (joint_name, Nm) or
#                 "tool_force_threshold" (force_direction in the TCP frame; zero = magnitude, N)
# condition_operator: "<", ">", "|<" (absolute value below), "|>" (absolute value above)
string condition_type
geometry_msgs/Vector3 force_direction
string joint_name
string condition_operator
float64 threshold
