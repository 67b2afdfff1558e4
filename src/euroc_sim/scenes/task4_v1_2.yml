# task4_v1_2: task3_v1 with hidden concrete blocks standing between objects and zones:
# block 0.1x0.75x0.75 m, wall 1x0.075x0.1 m.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/task3_v1_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task4_v1_2
  description: The objects lie far apart; bring each to its target zone near a corner of the table. The linear axes are enabled; the table holds more than the objects listed here, so look before you move.
  log_filename: euroc_c2s1_task4_v1_2.log
internal_description:
  objects:
    yellow_cube: {start_pose: [-0.55, -0.15, 0.025, 0.0, 0.0, 0.4]}
    cyan_cylinder: {start_pose: [0.35, 0.7, 0.04, 0.0, 0.0, 0.0]}
    red_handle: {start_pose: [0.6, -0.55, 0.025, 0.0, 0.0, 0.6]}
  obstacles:
    block:
      color: 'ff00ff'
      description: a tall concrete block
      surface_material: concrete
      shape:
        - {type: box, size: [0.1, 0.75, 0.75], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2400}
      start_pose: [-0.25, 0.35, 0.375, 0.0, 0.0, 1.5707963267948966]
    wall:
      color: '00ff00'
      description: a low concrete wall
      surface_material: concrete
      shape:
        - {type: box, size: [1.0, 0.075, 0.1], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2400}
      start_pose: [0.0, -0.55, 0.05, 0.0, 0.0, 0.7853981633974483]
