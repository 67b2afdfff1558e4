# Objects and target zones of layout v3 of tasks 1 and 2 (public).
public_description:
  objects:
    green_cube:
      color: '00ff00'
      description: a green cube of 4.5 cm
      surface_material: aluminium
      shape:
        - {type: box, size: [0.045, 0.045, 0.045], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2200}
    red_cylinder:
      color: 'ff0000'
      description: a red cylinder, 4 cm across and 12 cm long
      surface_material: aluminium
      shape:
        - {type: cylinder, radius: 0.02, length: 0.12, pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 2000}
    magenta_handle:
      color: 'ff00ff'
      description: 'a magenta handle, 40.5 cm long: a round bar of 2.5 cm with a 5.5 cm cube at each end'
      surface_material: aluminium
      shape:
        - type: cylinder
          radius: 0.0125
          length: 0.295
          pose: [0.0, 0.0, 0.0, 0.0, 1.5707963267948966, 0.0]
          density: 1100
        - {type: box, size: [0.055, 0.055, 0.055], pose: [-0.175, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1100}
        - {type: box, size: [0.055, 0.055, 0.055], pose: [0.175, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1100}
  target_zones:
    target_zone_1:
      expected_object: green_cube
      target_position: [0.6, -0.25, 0.0]
      max_distance: 0.05
    target_zone_2:
      expected_object: red_cylinder
      target_position: [0.1, 0.62, 0.0]
      max_distance: 0.05
    target_zone_3:
      expected_object: magenta_handle
      target_position: [-0.45, -0.42, 0.0]
      max_distance: 0.05
