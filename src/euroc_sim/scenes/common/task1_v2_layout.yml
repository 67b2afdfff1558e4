# Objects and target zones of layout v2 of tasks 1 and 2 (public).
public_description:
  objects:
    yellow_cube:
      color: 'ffff00'
      description: a yellow cube of 6 cm
      surface_material: aluminium
      shape:
        - {type: box, size: [0.06, 0.06, 0.06], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1200}
    magenta_cylinder:
      color: 'ff00ff'
      description: a magenta cylinder, 6 cm across and 9 cm long
      surface_material: aluminium
      shape:
        - {type: cylinder, radius: 0.03, length: 0.09, pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1300}
    cyan_handle:
      color: '00ffff'
      description: 'a cyan handle, 30.5 cm long: a square bar of 2 cm with a 4.5 cm cube at each end'
      surface_material: aluminium
      shape:
        - {type: box, size: [0.215, 0.02, 0.02], pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1600}
        - {type: box, size: [0.045, 0.045, 0.045], pose: [-0.13, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1600}
        - {type: box, size: [0.045, 0.045, 0.045], pose: [0.13, 0.0, 0.0, 0.0, 0.0, 0.0], density: 1600}
  target_zones:
    target_zone_1:
      expected_object: yellow_cube
      target_position: [0.4, -0.5, 0.0]
      max_distance: 0.05
    target_zone_2:
      expected_object: magenta_cylinder
      target_position: [-0.55, -0.25, 0.0]
      max_distance: 0.05
    target_zone_3:
      expected_object: cyan_handle
      target_position: [-0.05, -0.62, 0.0]
      max_distance: 0.05
