# task2_v1_1: the objects of task1_v1; typical calibration errors, objects moved and
# turned.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v1_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task2_v1_1
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v1_1.log
internal_description:
  objects:
    red_cube: {start_pose: [0.2, 0.5, 0.025, 0.0, 0.0, 1.1]}
    green_cylinder: {start_pose: [0.56, 0.05, 0.05, 0.0, 0.0, 0.0]}
    blue_handle: {start_pose: [-0.42, 0.42, 0.025, 0.0, 0.0, 0.9]}
