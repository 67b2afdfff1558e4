# task1_v3: pick and place, 7 DOF, no calibration errors.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v3_layout.yml]
public_description:
  task_name: task1_v3
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; the sensors are well calibrated.
  log_filename: euroc_c2s1_task1_v3.log
internal_description:
  objects:
    green_cube: {start_pose: [0.0, -0.48, 0.0225, 0.0, 0.0, 0.7]}
    red_cylinder: {start_pose: [-0.5, 0.15, 0.06, 0.0, 0.0, 0.0]}
    magenta_handle: {start_pose: [0.42, 0.33, 0.0275, 0.0, 0.0, -0.9]}
