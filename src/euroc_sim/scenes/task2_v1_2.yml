# task2_v1_2: the objects of task1_v1; calibration errors 1.6 times the typical ones,
# other positions.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v1_layout.yml]
public_description:
  task_name: task2_v1_2
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v1_2.log
internal_description:
  objects:
    red_cube: {start_pose: [0.55, -0.2, 0.025, 0.0, 0.0, -0.4]}
    green_cylinder: {start_pose: [-0.3, 0.45, 0.05, 0.0, 0.0, 0.0]}
    blue_handle: {start_pose: [0.35, 0.48, 0.025, 0.0, 0.0, -0.5]}
  calibration_errors:
    robot_base: [0.00245, 0.00849, 0.00375, -0.01204, -0.00662, 0.0096]
    mast_base: [-0.00037, 0.01004, -0.01636, 0.02226, 0.01986, -0.01526]
    scene_rgb_cam: [-0.00247, -0.00504, -0.00308, 0.00783, -0.00382, -0.00699]
    scene_depth_cam: [0.00147, 0.00274, -0.00076, 0.00112, -0.00432, 0.00336]
    tcp_rgb_cam: [0.00308, 0.00088, 0.00002, -0.00489, -0.00059, -0.00494]
    tcp_depth_cam: [0.00081, 0.00177, 0.0014, 0.00119, 0.00277, -0.00291]
