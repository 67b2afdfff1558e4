# Objects and target zones of layout v2 of tasks 3 and 4 (public).
public_description:
  objects:
    magenta_cube:
      color: 'ff00ff'
      description: a magenta cube of 5.5 cm
      surface_material: aluminium
      shape:
        - {type: box, size: [0.055, 0.055, 0.055], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1500}
    blue_cylinder:
      color: '0000ff'
      description: a blue cylinder, 5 cm across and 11 cm long
      surface_material: aluminium
      shape:
        - {type: cylinder, radius: 0.025, length: 0.11, pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1400}
    green_handle:
      color: '00ff00'
      description: 'a green handle, 37 cm long: a round bar of 2 cm with a 5 cm cube at each end'
      surface_material: aluminium
      shape:
        - type: cylinder
          radius: 0.01
          length: 0.27
          pose: [0.0, 0.0, 0.0, 0.0, 1.5707963267948966, 0.0]
          density: 1400
        - {type: box, size: [0.05, 0.05, 0.05], pose: [-0.16, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1400}
        - {type: box, size: [0.05, 0.05, 0.05], pose: [0.16, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1400}
  target_zones:
    target_zone_1:
      expected_object: magenta_cube
      target_position: [-0.85, 0.85, 0.0]
      max_distance: 0.05
    target_zone_2:
      expected_object: blue_cylinder
      target_position: [0.85, -0.85, 0.0]
      max_distance: 0.05
    target_zone_3:
      expected_object: green_handle
      target_position: [0.8, 0.8, 0.0]
      max_distance: 0.05
