"""Round trips of euroc_common.conversions, with stand-ins for the generated messages."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from euroc_common.conversions import (
    apply_symmetries,
    axis_angle_matrix,
    nearest_equivalent,
    numpy_to_voxelgrid,
    quaternion_to_matrix,
    rotation_angle,
    voxel_centers,
    voxel_indices,
    voxelgrid_to_numpy,
)
from euroc_common.errors import ConversionError


class FakeVoxelGrid:
    """Duck-typed euroc_msgs/VoxelGrid."""

    def __init__(self):
        self.header = None
        self.origin = SimpleNamespace(x=0.0, y=0.0, z=0.0)
        self.resolution = 0.0
        self.size_x = self.size_y = self.size_z = 0
        self.data = b""


def quat(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return [*(a * math.sin(angle / 2)), math.cos(angle / 2)]


def pose(axis=(0, 0, 1), angle=0.0, pos=(0.1, -0.2, 0.3)):
    t = np.eye(4)
    t[:3, :3] = axis_angle_matrix(axis, angle)
    t[:3, 3] = pos
    return t


# --------------------------------------------------------------------------- voxels


@settings(max_examples=50, deadline=None)
@given(
    st.tuples(st.integers(1, 6), st.integers(1, 6), st.integers(1, 6)),
    st.integers(0, 2**32 - 1),
)
def test_voxelgrid_round_trip(shape, seed):
    grid = np.random.default_rng(seed).integers(0, 3, size=shape).astype(np.uint8)
    msg = numpy_to_voxelgrid(grid, [1.0, -2.0, 0.5], 0.01, header="h", msg_class=FakeVoxelGrid)
    assert msg.header == "h"
    assert (msg.size_x, msg.size_y, msg.size_z) == shape
    back, origin, res = voxelgrid_to_numpy(msg)
    np.testing.assert_array_equal(back, grid)
    np.testing.assert_allclose(origin, [1.0, -2.0, 0.5])
    assert res == 0.01


def test_voxelgrid_is_x_fastest():
    grid = np.zeros((3, 2, 2), np.uint8)
    grid[1, 0, 0] = 1  # index 1
    grid[0, 1, 0] = 2  # index 3
    grid[0, 0, 1] = 1  # index 6
    msg = numpy_to_voxelgrid(grid, [0, 0, 0], 0.1, msg_class=FakeVoxelGrid)
    assert list(msg.data) == [0, 1, 0, 2, 0, 0, 1, 0, 0, 0, 0, 0]


def test_voxelgrid_accepts_a_list_of_ints():
    msg = FakeVoxelGrid()
    msg.size_x, msg.size_y, msg.size_z, msg.resolution = 2, 1, 1, 0.5
    msg.data = [2, 1]
    grid, _, _ = voxelgrid_to_numpy(msg)
    assert grid[0, 0, 0] == 2 and grid[1, 0, 0] == 1


@pytest.mark.parametrize(
    ("field", "value", "key"),
    [
        ("data", b"\x00\x00\x00", "data"),
        ("data", b"\x00\x03", "data[1]"),
        ("resolution", 0.0, "resolution"),
        ("resolution", float("nan"), "resolution"),
    ],
)
def test_voxelgrid_errors_name_the_field(field, value, key):
    msg = FakeVoxelGrid()
    msg.size_x, msg.size_y, msg.size_z, msg.resolution, msg.data = 2, 1, 1, 0.1, b"\x00\x00"
    setattr(msg, field, value)
    with pytest.raises(ConversionError) as err:
        voxelgrid_to_numpy(msg)
    assert err.value.field == key


def test_numpy_to_voxelgrid_rejects_bad_input():
    with pytest.raises(ConversionError, match="grid"):
        numpy_to_voxelgrid(np.zeros((2, 2)), [0, 0, 0], 0.1, msg_class=FakeVoxelGrid)
    with pytest.raises(ConversionError, match="grid"):
        numpy_to_voxelgrid(np.full((1, 1, 1), 5), [0, 0, 0], 0.1, msg_class=FakeVoxelGrid)
    with pytest.raises(ConversionError, match="origin"):
        numpy_to_voxelgrid(np.zeros((1, 1, 1)), [0, 0], 0.1, msg_class=FakeVoxelGrid)
    with pytest.raises(ConversionError, match="msg_class"):
        numpy_to_voxelgrid(np.zeros((1, 1, 1)), [0, 0, 0], 0.1)


def test_indices_and_centres_agree():
    origin, res = np.array([-1.0, 0.5, 0.0]), 0.02
    idx = np.array([[0, 0, 0], [3, 7, 11], [-1, 2, 0]])
    centres = voxel_centers(idx, origin, res)
    np.testing.assert_array_equal(voxel_indices(centres, origin, res), idx)


# --------------------------------------------------------------------------- symmetries


def test_quaternion_matrix_matches_axis_angle():
    q = quat([1, 2, 3], 0.7)
    np.testing.assert_allclose(quaternion_to_matrix(q), axis_angle_matrix([1, 2, 3], 0.7))
    obj = SimpleNamespace(x=q[0], y=q[1], z=q[2], w=q[3])
    np.testing.assert_allclose(quaternion_to_matrix(obj), quaternion_to_matrix(q))


def test_cube_has_24_equivalent_poses():
    gens = [quat(a, k * math.pi / 2) for a in np.eye(3) for k in (1, 2, 3)]
    gens += [quat(d, s * 2 * math.pi / 3) for d in ([1, 1, 1], [1, -1, 1], [-1, 1, 1], [1, 1, -1])
             for s in (1, 2)]  # fmt: skip
    gens += [quat(d, math.pi) for d in ([1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1],
                                        [0, 1, 1], [0, 1, -1])]  # fmt: skip
    t = pose([1, 1, 0], 0.3)
    poses = apply_symmetries(t, gens + [[0, 0, 0, 1]])
    assert len(poses) == 24
    np.testing.assert_allclose(poses[0], t)
    for p in poses:
        np.testing.assert_allclose(p[:3, 3], t[:3, 3])
        np.testing.assert_allclose(p[:3, :3] @ p[:3, :3].T, np.eye(3), atol=1e-12)


def test_continuous_axis_sampling_with_flip():
    t = pose([0, 1, 0], 0.4)
    flip = SimpleNamespace(x=1.0, y=0.0, z=0.0, w=0.0)
    poses = apply_symmetries(t, [flip], axis=SimpleNamespace(x=0, y=0, z=2), continuous_steps=8)
    assert len(poses) == 16
    for p in poses:  # the axis of revolution keeps its line
        assert abs(abs(p[:3, 2] @ t[:3, 2]) - 1.0) < 1e-12


def test_no_symmetries_gives_the_pose_itself():
    t = pose()
    assert len(apply_symmetries(t)) == 1
    out, angle = nearest_equivalent(t, pose(angle=1.0))
    np.testing.assert_allclose(out, t)
    assert angle == pytest.approx(1.0)


@settings(max_examples=60, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi), st.integers(0, 3))
def test_nearest_equivalent_undoes_a_symmetry(yaw, tilt, k):
    # A box with a square cross-section in xy: four-fold symmetry about z.
    quats = [quat([0, 0, 1], i * math.pi / 2) for i in range(1, 4)]
    ref = pose([1, 0, 0], tilt) @ pose([0, 0, 1], yaw)
    seen = ref @ pose([0, 0, 1], k * math.pi / 2, pos=(0, 0, 0))
    out, angle = nearest_equivalent(seen, ref, quats)
    assert angle < 1e-6
    np.testing.assert_allclose(out[:3, 3], seen[:3, 3])


@settings(max_examples=60, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-1.0, 1.0), st.booleans())
def test_nearest_equivalent_continuous_is_exact(spin, tilt, flipped):
    ref = pose([0, 1, 0], tilt)
    seen = ref @ pose([0, 0, 1], spin, pos=(0, 0, 0))
    if flipped:
        seen = seen @ pose([1, 0, 0], math.pi, pos=(0, 0, 0))
    out, angle = nearest_equivalent(seen, ref, [[1, 0, 0, 0]], axis=[0, 0, 1])
    assert angle < 1e-6
    # Never worse than the best sampled equivalent.
    sampled = min(rotation_angle(ref[:3, :3], p[:3, :3])
                  for p in apply_symmetries(seen, [[1, 0, 0, 0]], [0, 0, 1], 72))  # fmt: skip
    assert angle <= sampled + 1e-9
    np.testing.assert_allclose(out[:3, :3] @ out[:3, :3].T, np.eye(3), atol=1e-9)


def test_symmetry_errors():
    with pytest.raises(ConversionError, match="pose"):
        apply_symmetries(np.eye(3))
    with pytest.raises(ConversionError, match="quaternion"):
        apply_symmetries(np.eye(4), [[0, 0, 0, 0]])
    with pytest.raises(ConversionError, match="axis"):
        apply_symmetries(np.eye(4), axis=[1, 0])
    with pytest.raises(ConversionError, match="continuous_steps"):
        apply_symmetries(np.eye(4), axis=[0, 0, 1], continuous_steps=0)
