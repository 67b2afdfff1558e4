# euroc_state_machine: every parameter and its default (src/euroc_state_machine/README.md)
scene: task1_v1
user_id: am-robotics-repro
time_reserve: 25.0
module_timeout: 60.0
planning_time: 5.0
camera_update_divisor: 1
