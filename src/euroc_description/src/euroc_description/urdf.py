"""URDF of a scene's robot model (no xacro: generated from the description).

Only box, cylinder and sphere geometry, so that urdfdom (robot_state_publisher, RViz) and
pybullet read it alike.  Every link but the fixed root has an inertial; the fingers are
mimic joints of ``gripper``.  Each primitive is written as both collision and visual.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from .description import TaskDescription
from .model import Link, Primitive, RobotModel, build_model
from .poses import matrix_to_pose

ROBOT_NAME = "euroc_c2_robot"


def _num(x: float) -> str:
    return repr(float(x)) if x != 0.0 else "0"


def _nums(values) -> str:
    return " ".join(_num(v) for v in values)


def _origin(parent: ET.Element, T) -> None:
    p = matrix_to_pose(T)
    ET.SubElement(parent, "origin", xyz=_nums(p[:3]), rpy=_nums(p[3:]))


def _geometry(parent: ET.Element, prim: Primitive) -> None:
    g = ET.SubElement(parent, "geometry")
    if prim.type == "box":
        ET.SubElement(g, "box", size=_nums(prim.size))
    elif prim.type == "cylinder":
        ET.SubElement(g, "cylinder", radius=_num(prim.radius), length=_num(prim.length))
    else:
        ET.SubElement(g, "sphere", radius=_num(prim.radius))


def _link(root: ET.Element, link: Link, material: str, is_root: bool = False) -> None:
    el = ET.SubElement(root, "link", name=link.name)
    if is_root:  # the fixed root carries nothing (KDL refuses an inertial on the root)
        return
    inertial = ET.SubElement(el, "inertial")
    ET.SubElement(inertial, "origin", xyz=_nums(link.com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=_num(link.mass))
    I = link.inertia
    ET.SubElement(
        inertial,
        "inertia",
        ixx=_num(I[0, 0]),
        ixy=_num(I[0, 1]),
        ixz=_num(I[0, 2]),
        iyy=_num(I[1, 1]),
        iyz=_num(I[1, 2]),
        izz=_num(I[2, 2]),
    )
    for i, prim in enumerate(link.primitives):
        vis = ET.SubElement(el, "visual", name=f"{link.name}_{i}")
        _origin(vis, prim.origin)
        _geometry(vis, prim)
        ET.SubElement(vis, "material", name=material)
        col = ET.SubElement(el, "collision", name=f"{link.name}_{i}")
        _origin(col, prim.origin)
        _geometry(col, prim)


def model_to_urdf(model: RobotModel, name: str = ROBOT_NAME) -> str:
    """Serialise a RobotModel."""
    root = ET.Element("robot", name=name)
    materials: dict[tuple, str] = {}
    for link in model.links.values():
        if link.primitives and link.rgba not in materials:
            materials[link.rgba] = f"material_{len(materials)}"
    for rgba, mat in materials.items():
        ET.SubElement(ET.SubElement(root, "material", name=mat), "color", rgba=_nums(rgba))
    for link in model.links.values():
        _link(root, link, materials.get(link.rgba, ""), is_root=link.name == model.root)
    for j in model.joints.values():
        el = ET.SubElement(root, "joint", name=j.name, type=j.type)
        _origin(el, j.origin)
        ET.SubElement(el, "parent", link=j.parent)
        ET.SubElement(el, "child", link=j.child)
        if j.type == "fixed":
            continue
        ET.SubElement(el, "axis", xyz=_nums(np.asarray(j.axis)))
        lim = j.limit
        ET.SubElement(
            el,
            "limit",
            lower=_num(lim.lower),
            upper=_num(lim.upper),
            effort=_num(lim.effort),
            velocity=_num(lim.velocity),
        )
        ET.SubElement(el, "dynamics", damping="0", friction="0")
        if j.mimic is not None:
            src, mult, off = j.mimic
            ET.SubElement(el, "mimic", joint=src, multiplier=_num(mult), offset=_num(off))
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def generate_urdf(description: TaskDescription, offsets=None) -> str:
    """URDF text of the scene's robot (see ``model.build_model`` for ``offsets``)."""
    return model_to_urdf(build_model(description, offsets))
