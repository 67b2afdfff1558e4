# task5_v3: puzzle of four parts (1, 4, 5 and 6 cubes) into an L-shaped fixture, 7 DOF.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/typical_errors.yml]
public_description:
  task_name: task5_v3
  description: Put the four puzzle parts into the fixture at their relative target poses. Order matters. The linear axes are locked.
  log_filename: euroc_c2s1_task5_v3.log
  objects:
    puzzle_part_1:
      color: 'ff00ff'
      description: a magenta puzzle part of 1 cube (4.9 cm on a 5 cm grid)
      surface_material: wood
      shape:
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 700}
    puzzle_part_4:
      color: '0000ff'
      description: a blue puzzle part of 4 cubes (4.9 cm on a 5 cm grid)
      surface_material: wood
      shape:
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.05, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.1, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.0, 0.05, 0.0, 0.0, 0.0], density: 700}
    puzzle_part_5:
      color: '00ffff'
      description: a cyan puzzle part of 5 cubes (4.9 cm on a 5 cm grid)
      surface_material: wood
      shape:
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.1, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.05, 0.05, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.05, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.0, 0.05, 0.0, 0.0, 0.0], density: 700}
    puzzle_part_6:
      color: 'ff0000'
      description: a red puzzle part of 6 cubes (4.9 cm on a 5 cm grid)
      surface_material: wood
      shape:
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.05, 0.0, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.1, 0.0, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.0, 0.05, 0.0, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.05, 0.0, 0.05, 0.0, 0.0, 0.0], density: 700}
        - {type: box, size: [0.049, 0.049, 0.049], pose: [0.1, 0.0, 0.05, 0.0, 0.0, 0.0], density: 700}
  puzzle_fixture:
    pose: [0.48, 0.36, 0.0, 0.0, 0.0, 2.4]
    shape:
      - {type: box, size: [0.23, 0.02, 0.035], pose: [0.095, -0.01, 0.0175, 0.0, 0.0, 0.0], density: 2700}
      - {type: box, size: [0.02, 0.21, 0.035], pose: [-0.01, 0.105, 0.0175, 0.0, 0.0, 0.0], density: 2700}
  relative_puzzle_part_target_poses:
    puzzle_part_1: [0.075, 0.075, 0.0245, 0.0, 0.0, 0.0]
    puzzle_part_4: [0.025, 0.025, 0.0245, 0.0, 0.0, 0.0]
    puzzle_part_5: [0.025, 0.175, 0.0245, 0.0, 0.0, -1.5707963267948966]
    puzzle_part_6: [0.125, 0.025, 0.0245, 0.0, 0.0, 1.5707963267948966]
internal_description:
  objects:
    puzzle_part_1: {start_pose: [-0.4, 0.35, 0.0245, 0.0, 0.0, 0.3]}
    puzzle_part_4: {start_pose: [-0.5, -0.2, 0.0245, 0.0, 0.0, 1.2]}
    puzzle_part_5: {start_pose: [0.15, -0.55, 0.0245, 0.0, 0.0, -0.2]}
    puzzle_part_6: {start_pose: [0.55, -0.2, 0.0245, 0.0, 0.0, 0.7]}
