# task2_v3_1: the objects of task1_v3; typical calibration errors, objects moved and
# turned.
# Schema: docs/scene_schema.md.
includes: [common/base.yml, common/axes_locked.yml, common/task1_v3_layout.yml, common/typical_errors.yml]
public_description:
  task_name: task2_v3_1
  description: Pick up a cube, a cylinder and a handle and set each down in its target zone. The linear axes are locked; expect calibration errors and objects that are hard to localise.
  log_filename: euroc_c2s1_task2_v3_1.log
internal_description:
  objects:
    green_cube: {start_pose: [0.35, -0.55, 0.0225, 0.0, 0.0, 0.1]}
    red_cylinder: {start_pose: [-0.55, -0.05, 0.06, 0.0, 0.0, 0.0]}
    magenta_handle: {start_pose: [0.05, 0.45, 0.0275, 0.0, 0.0, 0.3]}
