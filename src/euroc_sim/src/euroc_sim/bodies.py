"""Rigid bodies of the scene (objects, obstacles, fixture, belt) from shape lists.

A shape list is the scene format's `shape: [{type: box, size, pose, density} |
{type: cylinder, radius, length, pose, density}]`, poses relative to the body's own
origin. This module computes mass properties (mass, centre of mass, principal
inertia) and writes a one-link URDF that pybullet loads, so that the physics sees the
true inertia of compound bodies such as handles and puzzle parts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from euroc_description import geometry
from euroc_description.poses import matrix_to_pose, pose_to_matrix


@dataclass(frozen=True)
class MassProperties:
    mass: float
    com: np.ndarray  # in the body frame
    inertia: np.ndarray  # 3x3 about the com, body axes


def mass_properties(shapes: list[dict], default_density: float = 1000.0) -> MassProperties:
    """Mass, centre of mass and inertia (about the com) of a union of shapes.

    Shapes are assumed not to overlap (the scenes' compounds touch at faces only).
    """
    parts = []
    for shape in shapes:
        T = pose_to_matrix(shape.get("pose", [0, 0, 0, 0, 0, 0]))
        density = float(shape.get("density", default_density))
        if shape["type"] == "box":
            m = geometry.box_volume(shape["size"]) * density
            parts.append((m, T, geometry.box_inertia(m, shape["size"])))
        else:
            r, h = shape["radius"], shape["length"]
            m = geometry.cylinder_volume(r, h) * density
            parts.append((m, T, geometry.cylinder_inertia(m, r, h)))
    total, com, inertia = geometry.combine_inertias(parts)
    if total <= 0:
        raise ValueError("a body needs a positive mass")
    return MassProperties(float(total), np.asarray(com, dtype=float), inertia)


def _principal_frame(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments and a right-handed rotation whose columns are the axes."""
    moments, axes = np.linalg.eigh(0.5 * (inertia + inertia.T))
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    return moments, axes


def _geometry_xml(shape: dict) -> str:
    if shape["type"] == "box":
        sx, sy, sz = shape["size"]
        return f'<box size="{sx:.6g} {sy:.6g} {sz:.6g}"/>'
    return f'<cylinder radius="{shape["radius"]:.6g}" length="{shape["length"]:.6g}"/>'


def _origin_xml(pose) -> str:
    x, y, z, r, p, w = (float(v) for v in pose)
    return f'<origin xyz="{x:.9g} {y:.9g} {z:.9g}" rpy="{r:.9g} {p:.9g} {w:.9g}"/>'


def body_urdf(
    name: str,
    shapes: list[dict],
    rgba: tuple[float, float, float, float],
    static: bool = False,
) -> str:
    """A one-link URDF of the body; a static body gets zero mass (pybullet: fixed)."""
    if not shapes:
        raise ValueError(f"body {name!r} has no shapes")
    if static:
        inertial = (
            '<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" '
            'iyy="0" iyz="0" izz="0"/></inertial>'
        )
    else:
        props = mass_properties(shapes)
        moments, axes = _principal_frame(props.inertia)
        T = np.eye(4)
        T[:3, :3] = axes
        T[:3, 3] = props.com
        moments = np.maximum(moments, 1e-9)
        inertial = (
            f'<inertial>{_origin_xml(matrix_to_pose(T))}<mass value="{props.mass:.9g}"/>'
            f'<inertia ixx="{moments[0]:.9g}" ixy="0" ixz="0" iyy="{moments[1]:.9g}" '
            f'iyz="0" izz="{moments[2]:.9g}"/></inertial>'
        )
    r, g, b, a = rgba
    parts = [f'<robot name="{name}"><link name="{name}">', inertial]
    for shape in shapes:
        origin = _origin_xml(shape.get("pose", [0, 0, 0, 0, 0, 0]))
        geometry = _geometry_xml(shape)
        parts.append(
            f'<visual>{origin}<geometry>{geometry}</geometry><material name="c">'
            f'<color rgba="{r:.4g} {g:.4g} {b:.4g} {a:.4g}"/></material></visual>'
        )
        parts.append(f"<collision>{origin}<geometry>{geometry}</geometry></collision>")
    parts.append("</link></robot>")
    return "".join(parts)
