# task1_v2: pick and place, 7 DOF, no calibration errors.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v2_layout.yml]
public_description:
  task_name: task1_v2
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; the sensors are well calibrated.
  log_filename: euroc_c2s1_task1_v2.log
internal_description:
  objects:
    yellow_cube: {start_pose: [-0.35, 0.4, 0.03, 0.0, 0.0, -0.5]}
    magenta_cylinder: {start_pose: [0.3, 0.5, 0.03, 1.5707963267948966, 0.0, 0.8]}
    cyan_handle: {start_pose: [0.58, -0.1, 0.0225, 0.0, 0.0, 1.2]}
