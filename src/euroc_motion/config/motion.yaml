# euroc_motion: every parameter and its default (src/euroc_motion/README.md)
planner: RRTConnect
planning_time: 5.0
max_wall_planning_time: 10.0
clearance_margin: 0.015
self_margin: 0.005
via_delta: 0.01
plan_delta: 0.02
require_observer: false
require_map: true
map_wait: 5.0
map_after_wait: 2.0
input_wait: 10.0
execution_timeout: 120.0
seed: 0
reach_time_per_pose: 0.05
