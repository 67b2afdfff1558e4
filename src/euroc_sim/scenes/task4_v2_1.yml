# task4_v2_1: task3_v2 with hidden concrete blocks standing between objects and zones:
# wall 1.55x0.075x0.1 m.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/task3_v2_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task4_v2_1
  description: The objects lie far apart; bring each to its target zone near a corner of the table. The linear axes are enabled; the table holds more than the objects listed here, so look before you move.
  log_filename: euroc_c2s1_task4_v2_1.log
internal_description:
  objects:
    magenta_cube: {start_pose: [0.65, 0.3, 0.0275, 0.0, 0.0, -0.3]}
    blue_cylinder: {start_pose: [-0.3, 0.62, 0.025, 1.5707963267948966, 0.0, 1.9]}
    green_handle: {start_pose: [-0.45, -0.6, 0.025, 0.0, 0.0, -0.4]}
  obstacles:
    wall:
      color: 'ff0000'
      description: a low concrete wall
      surface_material: concrete
      shape:
        - {type: box, size: [1.55, 0.075, 0.1], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2400}
      start_pose: [-0.4, -0.05, 0.05, 0.0, 0.0, 2.356194490192345]
