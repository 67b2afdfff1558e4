"""euroc_motion.maps.table_grid: the table below z = 0 and the boxes on it, nothing else."""

import numpy as np

from euroc_motion.maps import FREE, OCCUPIED, table_grid


def _cell(grid, origin, res, p):
    return grid[tuple(np.floor((np.asarray(p) - origin) / res).astype(int))]


def test_table_grid_holds_the_table_top_down_and_the_boxes():
    T = np.eye(4)
    T[:3, 3] = [0.2, -0.1, 0.05]
    grid, origin, res = table_grid((0.8, 0.6), [(T, [0.1, 0.1, 0.1])], 0.02, margin=0.1)
    # the corners: the table and its margin, on multiples of the resolution
    assert np.allclose(origin, [-0.5, -0.4, -0.05])
    assert grid.shape == (50, 40, 78)
    assert _cell(grid, origin, res, [0.0, 0.0, -0.03]) == OCCUPIED  # the table
    assert _cell(grid, origin, res, [0.45, 0.0, -0.03]) == FREE  # the margin, beside it
    assert _cell(grid, origin, res, [0.0, 0.0, 0.01]) == FREE  # above the table top
    assert _cell(grid, origin, res, [0.2, -0.1, 0.05]) == OCCUPIED  # the box
    assert _cell(grid, origin, res, [0.2, -0.1, 0.15]) == FREE  # above the box
    # the table's cells are those whose centres lie inside it, below z = 0
    c = [origin[k] + (np.arange(grid.shape[k]) + 0.5) * res for k in range(3)]
    below = c[2] < 0
    inside = np.ix_(np.abs(c[0]) < 0.4, np.abs(c[1]) < 0.3, below)
    assert np.all(grid[inside] == OCCUPIED)
    assert grid[:, :, below].sum() == grid[inside].size
