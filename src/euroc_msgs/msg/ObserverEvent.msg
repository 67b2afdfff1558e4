# One stop condition that fired (or a stop-now request that took effect), with what it
# meant. Published by euroc_observer on /euroc_observer/events.

# Stamp: simulation time at which the motion stopped; frame_id: empty.
std_msgs/Header header
# The index i of the condition in the list last sent with set_stop_conditions
# (the i of "stop_condition <i>" in move_along_joint_path's stop_reason).
int32 condition_index
# The condition's type, as euroc_c2_msgs/StopCondition: "joint_ext_torque_threshold" or
# "tool_force_threshold".
string condition_type
# The joint it watched (empty for tool_force_threshold).
string joint_name
# What the observer meant by it, human-readable (e.g. "contact above the object",
# "object slipped", "stop now: cancelled by motion").
string meaning
# The phase that was armed (one of the ArmStopConditions phase strings, or "stop_now").
string phase
# The relaxation level that was armed (0 = strictest).
uint8 relaxation_level
# The measured value when it fired (Nm or N), as far as the telemetry shows it.
float64 value
# The condition's threshold (Nm or N).
float64 threshold
