# task1_v1: pick and place, 7 DOF, no calibration errors.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v1_layout.yml]
public_description:
  task_name: task1_v1
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; the sensors are well calibrated.
  log_filename: euroc_c2s1_task1_v1.log
internal_description:
  objects:
    red_cube: {start_pose: [0.45, 0.3, 0.025, 0.0, 0.0, 0.3]}
    green_cylinder: {start_pose: [0.5, -0.25, 0.05, 0.0, 0.0, 0.0]}
    blue_handle: {start_pose: [-0.1, 0.55, 0.025, 0.0, 0.0, 0.2]}
