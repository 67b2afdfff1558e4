# task4_v2_2: task3_v2 with hidden concrete blocks standing between objects and zones:
# block 0.1x0.75x0.75 m, wall 1x0.075x0.1 m.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/task3_v2_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task4_v2_2
  description: The objects lie far apart; bring each to its target zone near a corner of the table. The linear axes are enabled; the table holds more than the objects listed here, so look before you move.
  log_filename: euroc_c2s1_task4_v2_2.log
internal_description:
  objects:
    magenta_cube: {start_pose: [0.65, 0.3, 0.0275, 0.0, 0.0, -0.3]}
    blue_cylinder: {start_pose: [-0.3, 0.62, 0.025, 1.5707963267948966, 0.0, 1.9]}
    green_handle: {start_pose: [-0.45, -0.6, 0.025, 0.0, 0.0, -0.4]}
  obstacles:
    block:
      color: 'ffff00'
      description: a tall concrete block
      surface_material: concrete
      shape:
        - {type: box, size: [0.1, 0.75, 0.75], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2400}
      start_pose: [0.25, 0.6, 0.375, 0.0, 0.0, 0.0]
    wall:
      color: '00ffff'
      description: a low concrete wall
      surface_material: concrete
      shape:
        - {type: box, size: [1.0, 0.075, 0.1], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2400}
      start_pose: [0.3, -0.35, 0.05, 0.0, 0.0, 0.0]
