# euroc_grasping: every parameter and its default (src/euroc_grasping/README.md).
# The node's own, then every field of GraspConfig (grasps.py) under its name, then every
# field of PlaceConfig (places.py) with the prefix place_.
description_topic: /euroc/description
description_wait: 10.0
reachability_service: /euroc_motion/check_reachability
reachability_timeout: 0.5
touch_margin: 0.02
touch_above: 0.06
# GraspConfig
stroke_margin: 0.005
approach_clearance: 0.01
pregrasp_distance: 0.1
retreat_height: 0.1
tip_clearance: 0.005
body_clearance: 0.005
min_contact_depth: 0.01
end_clearance: 0.008
min_contact_below_axis: 0.005
tilt_angles_deg: [30.0]
cylinder_angles: 12
table_z: 0.0
table_clearance: 0.015
max_raise: 0.03
top_angle_deg: 30.0
side_angle_deg: 20.0
friction: 1.0
safety_factor: 4.0
min_grip_force: 20.0
max_grip_force: 60.0
turn_safety: 2.0
weight_com: 10.0
weight_approach: 0.2
weight_clearance: 5.0
clearance_target: 0.02
own_voxel_margin: 0.012
unknown_is_occupied: false
max_grasps: 10
max_reach_checks: 24  # GraspConfig's own default (offline use) is 60
point_spacing: 0.0025
# PlaceConfig
place_release_height: 0.005
place_pre_place_height: 0.1
place_retreat_distance: 0.1
place_yaw_steps: 8
place_max_places: 3
place_table_clearance: 0.002
place_object_clearance: 0.015
