# task6_v3: conveyor belt, ten red cubes, 9 DOF.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/typical_errors.yml]
public_description:
  task_name: task6_v3
  description: Red cubes arrive one by one on a conveyor belt that runs faster for every cube; put each into the target zone. The first cube drops by itself, every further one on request_next_object.
  log_filename: euroc_c2s1_task6_v3.log
  target_zones:
    target_zone:
      expected_object: red_cube
      target_position: [0.52, -0.42, 0.0]
      max_distance: 0.4
  conveyor_belt:
    move_direction_and_length: [0.3473, 1.9696, 0.0]
    drop_center_point: [-0.75, -0.95, 0.05]
    drop_deviation: [0.075, 0.015, 0.0]
    start_speed: 0.005
    end_speed: 0.5
    n_objects: 10
    object_template:
      color: 'ff0000'
      description: a red cube of 5 cm
      surface_material: aluminium
      shape:
        - {type: box, size: [0.05, 0.05, 0.05], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2000}
    width: 0.3
internal_description:
  conveyor_belt:
    friction: 0.3
    drop_seed: null
    drop_distribution: uniform
    drop_yaw_deviation: 0.785
    drop_height: 0.02
    upstream_length: 0.1
    speed_profile: linear
