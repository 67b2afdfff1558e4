# task2_v3_3: the objects of task1_v3; calibration errors 2.4 times the typical ones,
# noisier depth, the objects crowded together.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v3_layout.yml]
public_description:
  task_name: task2_v3_3
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v3_3.log
internal_description:
  objects:
    green_cube: {start_pose: [0.15, -0.55, 0.0225, 0.0, 0.0, 0.3]}
    red_cylinder: {start_pose: [0.3, -0.52, 0.06, 0.0, 0.0, 0.0]}
    magenta_handle: {start_pose: [0.25, -0.38, 0.0275, 0.0, 0.0, 0.15]}
  calibration_errors:
    robot_base: [-0.00887, -0.00516, -0.0101, 0.00334, -0.00959, 0.02299]
    mast_base: [-0.01538, -0.01481, -0.01932, 0.01239, -0.03592, 0.03291]
    scene_rgb_cam: [-0.00342, 0.00323, 0.00837, -0.004, -0.01594, 0.00328]
    scene_depth_cam: [0.00478, -0.00042, 0.00005, 0.0049, -0.00679, -0.00012]
    tcp_rgb_cam: [0.00458, -0.00143, -0.00017, -0.00052, 0.00577, -0.00872]
    tcp_depth_cam: [-0.00088, 0.00196, 0.00289, -0.00578, 0.00228, -0.00091]
  sensors:
    scene_rgb_cam:
      noise: {rgb: 6.0}
    scene_depth_cam:
      noise: {depth: 0.015}
    tcp_rgb_cam:
      noise: {rgb: 5.0}
    tcp_depth_cam:
      noise: {depth: 0.004}
