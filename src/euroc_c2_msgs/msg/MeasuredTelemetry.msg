# What the simulator measures at this instant, one entry per joint of Telemetry.joint_names.
# torque: arm joints and gripper (zeros elsewhere); external_torque: arm joints only,
# the gripper entry equals its torque.
float64[] position
float64[] torque
float64[] external_torque
