# task2_v2_1: the objects of task1_v2; typical calibration errors, objects moved and
# turned.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v2_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task2_v2_1
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v2_1.log
internal_description:
  objects:
    yellow_cube: {start_pose: [-0.55, 0.1, 0.03, 0.0, 0.0, 0.2]}
    magenta_cylinder: {start_pose: [0.1, 0.55, 0.03, 1.5707963267948966, 0.0, -0.3]}
    cyan_handle: {start_pose: [0.5, 0.3, 0.0225, 0.0, 0.0, 0.6]}
