# task3_v1: objects far apart, zones near the corners, 9 DOF, realistically calibrated.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/task3_v1_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task3_v1
  description: The objects lie far apart; bring each to its target zone near a corner of the table. The linear axes are enabled.
  log_filename: euroc_c2s1_task3_v1.log
internal_description:
  objects:
    yellow_cube: {start_pose: [-0.55, -0.15, 0.025, 0.0, 0.0, 0.4]}
    cyan_cylinder: {start_pose: [0.35, 0.7, 0.04, 0.0, 0.0, 0.0]}
    red_handle: {start_pose: [0.6, -0.55, 0.025, 0.0, 0.0, 0.6]}
