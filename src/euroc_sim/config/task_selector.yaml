# euroc_c2_task_selector: every parameter and its default (src/euroc_sim/README.md)
scene_dirs: ""
real_time_factor: 1.0
seed: 0
log_dir: ""  # empty: $ROS_HOME/euroc_logs ($ROS_HOME unset: ~/.ros)
calibration_errors: true
evaluation: false
record_dir: ""
record_period: 1.0
faults: ""  # a fault schedule (src/euroc_sim/README.md, Faults); empty: none
