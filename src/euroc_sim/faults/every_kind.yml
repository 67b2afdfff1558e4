# Every kind of fault once, for task2_v1_1 (three objects: red_cube, green_cylinder,
# blue_handle; typical calibration errors). No scene has fewer objects; task1_v1 has the
# same ones and runs this file too, but has no calibration errors to scale.
#   roslaunch launch/task.launch scene:=task2_v1_1 faults:=$(rospack find euroc_sim)/faults/every_kind.yml
# Format and rules: src/euroc_sim/README.md (section Faults).
seed: 3
faults:
  # the first held object lifted 5 cm above the table while the arm moves: no grip for 0.25 s
  - {kind: slip, after: 0.0, duration: 0.25}
  # the mast's pair of cameras (scene_rgb_cam and scene_depth_cam) sends nothing for 6 s
  - {kind: camera_dropout, sensor: scene_cam, after: 5.0, duration: 6.0}
  # the depth camera at the TCP: 3 cm of extra depth noise for 4 s
  - {kind: camera_noise, sensor: tcp_depth_cam, after: 12.0, duration: 4.0, depth_sigma: 0.03}
  # the RGB camera at the TCP: 40 units of extra colour noise for 4 s
  - {kind: camera_noise, sensor: tcp_rgb_cam, after: 12.0, duration: 4.0, rgb_sigma: 40}
  # a 35 cm post on the way of the first object gripped to its zone
  - {kind: new_obstacle, on: first_grip, size: [0.06, 0.06, 0.35]}
  # at 30 s, an object neither held nor in its zone slides 4 cm
  - {kind: push_object, after: 30.0, object: any, distance: 0.04}
  # the hidden calibration errors twice as large
  - {kind: calibration_scale, factor: 2.0}
  # one call in ten of these refused, all run long
  - kind: service_error
    after: 0.0
    duration: .inf
    probability: 0.1
    services: [search_ik_solution, move_along_joint_path, get_forward_kinematics]
  # one call in ten of these answered 1.5 s (wall) late
  - kind: service_late
    after: 0.0
    duration: .inf
    probability: 0.1
    delay: 1.5
    services: [set_stop_conditions, get_timing_along_joint_path, search_ik_solution]
