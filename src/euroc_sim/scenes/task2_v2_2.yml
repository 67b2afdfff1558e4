# task2_v2_2: the objects of task1_v2; calibration errors 1.6 times the typical ones,
# other positions.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v2_layout.yml]
public_description:
  task_name: task2_v2_2
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v2_2.log
internal_description:
  objects:
    yellow_cube: {start_pose: [0.6, 0.05, 0.03, 0.0, 0.0, 1.0]}
    magenta_cylinder: {start_pose: [-0.35, 0.45, 0.03, 1.5707963267948966, 0.0, 2.2]}
    cyan_handle: {start_pose: [0.2, 0.55, 0.0225, 0.0, 0.0, 0.1]}
  calibration_errors:
    robot_base: [0.00778, -0.00313, -0.00466, -0.00347, -0.00995, 0.01302]
    mast_base: [0.00949, 0.00688, 0.01521, -0.01356, -0.02963, 0.00783]
    scene_rgb_cam: [0.00187, -0.00519, 0.00325, 0.01042, -0.00378, 0.00138]
    scene_depth_cam: [0.00093, 0.00131, 0.00277, 0.00191, 0.00454, -0.00263]
    tcp_rgb_cam: [-0.00145, 0.00251, -0.00136, -0.0059, -0.00048, 0.00371]
    tcp_depth_cam: [-0.00075, 0.0009, 0.0021, -0.00249, -0.0032, 0.00105]
