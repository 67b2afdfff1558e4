# task2_v3_2: the objects of task1_v3; calibration errors 1.6 times the typical ones,
# other positions.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v3_layout.yml]
public_description:
  task_name: task2_v3_2
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v3_2.log
internal_description:
  objects:
    green_cube: {start_pose: [-0.1, -0.58, 0.0225, 0.0, 0.0, -0.8]}
    red_cylinder: {start_pose: [0.45, 0.4, 0.06, 0.0, 0.0, 0.0]}
    magenta_handle: {start_pose: [-0.48, 0.25, 0.0275, 0.0, 0.0, 1.3]}
  calibration_errors:
    robot_base: [-0.0001, -0.00253, -0.00926, -0.00184, -0.00408, 0.01615]
    mast_base: [0.00957, 0.0041, 0.01613, 0.01956, 0.00602, -0.02653]
    scene_rgb_cam: [-0.00393, 0.00035, -0.00504, 0.01064, -0.00323, 0.00106]
    scene_depth_cam: [-0.00109, 0.00269, -0.00134, 0.00153, 0.0046, 0.00277]
    tcp_rgb_cam: [-0.00218, 0.00107, -0.00208, 0.00504, -0.00138, -0.00463]
    tcp_depth_cam: [-0.00014, 0.00237, -0.00034, -0.00349, 0.00039, 0.00229]
