# Objects and target zones of layout v3 of tasks 3 and 4 (public).
public_description:
  objects:
    cyan_cube:
      color: '00ffff'
      description: a cyan cube of 5 cm
      surface_material: aluminium
      shape:
        - {type: box, size: [0.05, 0.05, 0.05], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2400}
    yellow_cylinder:
      color: 'ffff00'
      description: a yellow cylinder, 4.4 cm across and 13 cm long
      surface_material: aluminium
      shape:
        - {type: cylinder, radius: 0.022, length: 0.13, pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1700}
    blue_handle:
      color: '0000ff'
      description: 'a blue handle, 34.5 cm long: a square bar of 2.5 cm with a 4.5 cm cube at each end'
      surface_material: aluminium
      shape:
        - {type: box, size: [0.255, 0.025, 0.025], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
        - {type: box, size: [0.045, 0.045, 0.045], pose: [-0.15, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
        - {type: box, size: [0.045, 0.045, 0.045], pose: [0.15, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
  target_zones:
    target_zone_1:
      expected_object: cyan_cube
      target_position: [-0.85, 0.85, 0.0]
      max_distance: 0.05
    target_zone_2:
      expected_object: yellow_cylinder
      target_position: [-0.85, -0.85, 0.0]
      max_distance: 0.05
    target_zone_3:
      expected_object: blue_handle
      target_position: [0.8, 0.8, 0.0]
      max_distance: 0.05
