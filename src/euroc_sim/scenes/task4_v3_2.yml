# task4_v3_2: task3_v3 with hidden concrete blocks standing between objects and zones:
# block 0.1x0.75x0.75 m, wall 1x0.075x0.1 m.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/task3_v3_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task4_v3_2
  description: The objects lie far apart; bring each to its target zone near a corner of the table. The linear axes are enabled; the table holds more than the objects listed here, so look before you move.
  log_filename: euroc_c2s1_task4_v3_2.log
internal_description:
  objects:
    cyan_cube: {start_pose: [0.1, -0.7, 0.025, 0.0, 0.0, 1.0]}
    yellow_cylinder: {start_pose: [0.7, 0.1, 0.065, 0.0, 0.0, 0.0]}
    blue_handle: {start_pose: [-0.62, 0.3, 0.0225, 0.0, 0.0, 1.4]}
  obstacles:
    block:
      color: 'ff0000'
      description: a tall concrete block
      surface_material: concrete
      shape:
        - {type: box, size: [0.1, 0.75, 0.75], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2400}
      start_pose: [-0.45, -0.35, 0.375, 0.0, 0.0, 1.5707963267948966]
    wall:
      color: 'ff00ff'
      description: a low concrete wall
      surface_material: concrete
      shape:
        - {type: box, size: [1.0, 0.075, 0.1], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2400}
      start_pose: [0.35, 0.35, 0.05, 0.0, 0.0, 1.5707963267948966]
