# task2_v1_3: the objects of task1_v1; calibration errors 2.4 times the typical ones,
# noisier depth, the objects crowded together.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v1_layout.yml]
public_description:
  task_name: task2_v1_3
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v1_3.log
internal_description:
  objects:
    red_cube: {start_pose: [0.38, 0.44, 0.025, 0.0, 0.0, 0.6]}
    green_cylinder: {start_pose: [0.55, 0.3, 0.05, 0.0, 0.0, 0.0]}
    blue_handle: {start_pose: [0.52, 0.07, 0.025, 0.0, 0.0, 1.75]}
  calibration_errors:
    robot_base: [0.00878, -0.01018, 0.00516, -0.01347, 0.01204, -0.01747]
    mast_base: [-0.00888, -0.00759, -0.02632, 0.01948, -0.03544, -0.02986]
    scene_rgb_cam: [-0.00438, 0.00577, -0.0063, 0.01658, -0.00021, -0.00241]
    scene_depth_cam: [0.00186, -0.00054, -0.00439, -0.00274, 0.00083, 0.00787]
    tcp_rgb_cam: [0.00055, 0.00099, -0.00466, -0.00158, -0.00016, 0.01035]
    tcp_depth_cam: [0.00341, 0.00025, 0.00113, -0.0006, -0.00625, 0.00014]
  sensors:
    scene_rgb_cam:
      noise: {rgb: 6.0}
    scene_depth_cam:
      noise: {depth: 0.015}
    tcp_rgb_cam:
      noise: {rgb: 5.0}
    tcp_depth_cam:
      noise: {depth: 0.004}
