# The linear axes are locked (tasks 1, 2 and 5): the arm works with its 7 joints from
# the table centre.  Public: speed limit 0; internal: range 0.
public_description:
  two_axes_table:
    speed_limit: [0.0, 0.0]
internal_description:
  two_axes_table:
    range: [0.0, 0.0]
