# Objects and target zones of layout v1 of tasks 1 and 2 (public).
public_description:
  objects:
    red_cube:
      color: 'ff0000'
      description: a red cube of 5 cm
      surface_material: aluminium
      shape:
        - {type: box, size: [0.05, 0.05, 0.05], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2000}
    green_cylinder:
      color: '00ff00'
      description: a green cylinder, 5 cm across and 10 cm long
      surface_material: aluminium
      shape:
        - {type: cylinder, radius: 0.025, length: 0.1, pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
    blue_handle:
      color: '0000ff'
      description: 'a blue handle, 35 cm long: a round bar of 2 cm with a 5 cm cube at each end'
      surface_material: aluminium
      shape:
        - type: cylinder
          radius: 0.01
          length: 0.25
          pose: [0.0, 0.0, 0.0, 0.0, 1.5707963267948966, 0.0]
          density: 1500
        - {type: box, size: [0.05, 0.05, 0.05], pose: [-0.15, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
        - {type: box, size: [0.05, 0.05, 0.05], pose: [0.15, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
  target_zones:
    target_zone_1:
      expected_object: red_cube
      target_position: [-0.4, -0.4, 0.0]
      max_distance: 0.05
    target_zone_2:
      expected_object: green_cylinder
      target_position: [0.05, -0.55, 0.0]
      max_distance: 0.05
    target_zone_3:
      expected_object: blue_handle
      target_position: [-0.55, 0.1, 0.0]
      max_distance: 0.05
