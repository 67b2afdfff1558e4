# task3_v2: objects far apart, zones near the corners, 9 DOF, realistically calibrated.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/task3_v2_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task3_v2
  description: The objects lie far apart; bring each to its target zone near a corner of the table. The linear axes are enabled.
  log_filename: euroc_c2s1_task3_v2.log
internal_description:
  objects:
    magenta_cube: {start_pose: [0.65, 0.3, 0.0275, 0.0, 0.0, -0.3]}
    blue_cylinder: {start_pose: [-0.3, 0.62, 0.025, 1.5707963267948966, 0.0, 1.9]}
    green_handle: {start_pose: [-0.45, -0.6, 0.025, 0.0, 0.0, -0.4]}
