# What the simulator commands at this instant, one entry per joint of Telemetry.joint_names.
float64[] position
float64[] velocity
float64[] acceleration
