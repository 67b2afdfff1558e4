# task3_v3: objects far apart, zones near the corners, 9 DOF, realistically calibrated.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/task3_v3_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task3_v3
  description: The objects lie far apart; bring each to its target zone near a corner of the table. The linear axes are enabled.
  log_filename: euroc_c2s1_task3_v3.log
internal_description:
  objects:
    cyan_cube: {start_pose: [0.1, -0.7, 0.025, 0.0, 0.0, 1.0]}
    yellow_cylinder: {start_pose: [0.7, 0.1, 0.065, 0.0, 0.0, 0.0]}
    blue_handle: {start_pose: [-0.62, 0.3, 0.0225, 0.0, 0.0, 1.4]}
