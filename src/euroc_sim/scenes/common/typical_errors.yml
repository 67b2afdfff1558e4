# "Realistically calibrated": the typical hidden calibration errors, used from task 2 on.
# Each entry is [dx, dy, dz, droll, dpitch, dyaw] (m, rad), composed on the right of the
# described pose of that frame: T_true = T_described * T(error).  robot_base is world ->
# axes base, mast_base world -> mast foot, the cameras their mount -> camera pose.
# robot_base: 5.4 mm, 0.56 deg; mast_base: 10.8 mm, 1.19 deg.
internal_description:
  calibration_errors:
    robot_base: [0.004, -0.003, 0.002, 0.0035, -0.003, 0.0085]
    mast_base: [0.008, 0.006, -0.004, 0.006, -0.012, 0.016]
    scene_rgb_cam: [0.003, -0.002, 0.002, 0.004, -0.003, 0.005]
    scene_depth_cam: [0.001, 0.0015, -0.001, 0.002, 0.001, -0.002]
    tcp_rgb_cam: [0.0015, -0.001, 0.001, 0.003, 0.002, -0.003]
    tcp_depth_cam: [-0.001, 0.001, 0.0005, -0.002, 0.0015, 0.001]
