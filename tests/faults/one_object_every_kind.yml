# Every kind of fault, for task2_v1_1 with its red cube alone (tests/end_to_end_faults.test;
# the scan takes about 60 s of simulated time, the pick follows). Format: src/euroc_sim/README.md
# (section Faults).
seed: 5
faults:
  # the mast's cameras silent for 4 s while the scan's first views are captured
  - {kind: camera_dropout, sensor: scene_cam, after: 2.0, duration: 4.0}
  # heavy depth noise on the mast's depth camera for 3 s in the middle of the scan
  - {kind: camera_noise, sensor: scene_depth_cam, after: 20.0, duration: 3.0, depth_sigma: 0.04}
  # the cube slides 4 cm once the mast has seen it, before it is picked
  - {kind: push_object, after: 40.0, object: red_cube, distance: 0.04}
  # a 35 cm post on the way from the cube to its zone, once the cube is gripped
  - {kind: new_obstacle, on: first_grip, size: [0.06, 0.06, 0.35]}
  # no grip for 0.25 s the first time the held cube moves 5 cm above the table
  - {kind: slip, after: 0.0, duration: 0.25}
  # the hidden calibration errors twice the scene's
  - {kind: calibration_scale, factor: 2.0}
  # one request in ten refused
  - kind: service_error
    after: 0.0
    duration: .inf
    probability: 0.1
    services: [move_along_joint_path, set_stop_conditions, set_object_load, get_timing_along_joint_path]
  # one request in ten answered a second late
  - kind: service_late
    after: 0.0
    duration: .inf
    probability: 0.1
    delay: 1.0
    services: [set_stop_conditions, get_timing_along_joint_path, get_estimated_external_force]
