# task2_v2_3: the objects of task1_v2; calibration errors 2.4 times the typical ones,
# noisier depth, the objects crowded together.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v2_layout.yml]
public_description:
  task_name: task2_v2_3
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v2_3.log
internal_description:
  objects:
    yellow_cube: {start_pose: [-0.22, 0.52, 0.03, 0.0, 0.0, 0.4]}
    magenta_cylinder: {start_pose: [-0.06, 0.6, 0.03, 1.5707963267948966, 0.0, 0.2]}
    cyan_handle: {start_pose: [0.16, 0.54, 0.0225, 0.0, 0.0, -0.45]}
  calibration_errors:
    robot_base: [-0.0067, -0.00443, 0.01195, 0.01398, -0.00804, 0.01927]
    mast_base: [0.01749, -0.01593, -0.01643, -0.00311, -0.01719, -0.04713]
    scene_rgb_cam: [-0.00818, 0.00287, -0.00412, 0.00975, 0.01328, -0.00306]
    scene_depth_cam: [0.00271, -0.0011, 0.0038, 0.00315, -0.00737, -0.00245]
    tcp_rgb_cam: [-0.00097, 0.00088, 0.00462, -0.00573, -0.00027, 0.00876]
    tcp_depth_cam: [-0.00195, -0.00302, 0.00022, -0.00544, 0.00306, 0.00071]
  sensors:
    scene_rgb_cam:
      noise: {rgb: 6.0}
    scene_depth_cam:
      noise: {depth: 0.015}
    tcp_rgb_cam:
      noise: {rgb: 5.0}
    tcp_depth_cam:
      noise: {depth: 0.004}
