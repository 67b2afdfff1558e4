# A joint configuration, in the order of the accompanying joint_names (m or rad).
float64[] q
