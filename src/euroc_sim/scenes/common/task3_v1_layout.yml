# Objects and target zones of layout v1 of tasks 3 and 4 (public).
public_description:
  objects:
    yellow_cube:
      color: 'ffff00'
      description: a yellow cube of 5 cm
      surface_material: aluminium
      shape:
        - {type: box, size: [0.05, 0.05, 0.05], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2000}
    cyan_cylinder:
      color: '00ffff'
      description: a cyan cylinder, 6 cm across and 8 cm long
      surface_material: aluminium
      shape:
        - {type: cylinder, radius: 0.03, length: 0.08, pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1200}
    red_handle:
      color: 'ff0000'
      description: 'a red handle, 33 cm long: a square bar of 2 cm with a 5 cm cube at each end'
      surface_material: aluminium
      shape:
        - {type: box, size: [0.23, 0.02, 0.02], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
        - {type: box, size: [0.05, 0.05, 0.05], pose: [-0.14, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
        - {type: box, size: [0.05, 0.05, 0.05], pose: [0.14, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
  target_zones:
    target_zone_1:
      expected_object: yellow_cube
      target_position: [0.85, 0.85, 0.0]
      max_distance: 0.05
    target_zone_2:
      expected_object: cyan_cylinder
      target_position: [-0.85, -0.85, 0.0]
      max_distance: 0.05
    target_zone_3:
      expected_object: red_handle
      target_position: [-0.8, 0.8, 0.0]
      max_distance: 0.05
