# Shared by every scene: the table, the robot's limits and frames, the camera mast and
# the four cameras (public), and the sensor noise, the axis ranges and the physics
# (internal).  Scenes override what differs.  Schema: docs/scene_schema.md.
public_description:
  time_limit: 600
  table:
    size: [2.0, 2.0]
  robot:
    # world -> axes base.  The LWR stands at the table centre on two linear axes.
    pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    speed_limit: [1.745, 1.745, 2.793, 2.793, 4.712, 3.665, 3.665]
    acceleration_limit: [8.7266, 8.7266, 8.7266, 8.7266, 8.7266, 8.7266, 8.7266]
    gripper_speed_limit: 0.2
    gripper_acceleration_limit: 0.1
    # lwr_link_7 -> gripper base; gripper base -> TCP (TCP z = approach direction).
    gripper_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    gripper_tcp: [0.0, 0.0, 0.093, 0.0, 0.0, 0.0]
  two_axes_table:
    speed_limit: [0.5, 0.5]
    acceleration_limit: [1.0, 1.0]
  mast_of_cam:
    # The mast stands on the floor (the table top is 0.75 m above it), 0.2 m beyond the
    # +x edge of the table, turned (yaw pi) so that its x axis points at the table
    # centre.  The pan-tilt head is 2.0 m above the mast foot, i.e. 1.25 m above the
    # table top.  At cam_pan = cam_tilt = 0 the cameras look along -x of the world,
    # horizontally; cam_tilt (about +y, positive looks down) of about 0.85 rad centres
    # the table, 1.45 rad shows its near edge and 0.55 rad its far edge; cam_pan of
    # +-0.45 rad reaches the far corners.
    base_pose: [1.2, 0.0, -0.75, 0.0, 0.0, 3.141592653589793]
    pan_tilt_base: [0.0, 0.0, 2.0, 0.0, 0.0, 0.0]
    speed_limit: [1.0, 1.0]
    acceleration_limit: [2.0, 2.0]
  sensors:
    # Camera frames: x forward, y left, z up (the optical frames are derived).
    scene_rgb_cam:
      update_rate: 30
      # Relative to the pan-tilt head link (cam_tilt_link): 5 cm ahead of the tilt axis,
      # 6 cm above it, 2 cm to the left, aligned with the head.
      pose: [0.05, 0.02, 0.06, 0.0, 0.0, 0.0]
      camera:
        horizontal_fov: 1.047
        image: {width: 640, height: 480}
    scene_depth_cam:
      update_rate: 30
      # 4 cm to the right of the RGB camera: the sensor pair is centred on the head.
      relative_pose:
        from: scene_rgb_cam
        pose: [0.0, -0.04, 0.0, 0.0, 0.0, 0.0]
      camera:
        horizontal_fov: 1.047
        image: {width: 640, height: 480}
    tcp_rgb_cam:
      update_rate: 30
      # Relative to the gripper base: beside the gripper body (which spans x +-0.03),
      # 5.5 cm along -x, 3 cm up the approach axis, 2 cm to +y; pitch -pi/2 turns the
      # camera's x (forward) onto the gripper's z (the approach direction); the camera's
      # y is the gripper's y (the closing line) and its z (image up) the gripper's -x,
      # so the fingers lie below the image centre, outside the field of view.
      pose: [-0.055, 0.02, 0.03, 0.0, -1.5707963267948966, 0.0]
      camera:
        horizontal_fov: 1.047
        image: {width: 640, height: 480}
    tcp_depth_cam:
      update_rate: 30
      relative_pose:
        from: tcp_rgb_cam
        pose: [0.0, -0.04, 0.0, 0.0, 0.0, 0.0]
      camera:
        horizontal_fov: 1.047
        image: {width: 640, height: 480}
internal_description:
  two_axes_table:
    range: [0.92, 0.92]
  sensors:
    scene_rgb_cam:
      noise: {rgb: 3.0}
    scene_depth_cam:
      noise: {depth: 0.01}
    tcp_rgb_cam:
      noise: {rgb: 3.0}
    tcp_depth_cam:
      noise: {depth: 0.0025}
  physics:
    time_step: 0.001
    gravity: 9.8
    # Coulomb friction coefficients of contact pairs: `default` for any pair (objects on
    # the table, on each other, on the robot), `gripper_finger` for a finger on an
    # object (aluminium).  The belt's own coefficient is conveyor_belt.friction.
    friction:
      default: 0.6
      gripper_finger: 1.0
