"""Export a ``HandSpec`` as URDF or MJCF (collision primitives as collision and visual geometry).

The exported files load in pytorch-kinematics (URDF), MuJoCo (MJCF) and Newton's ``ModelBuilder.add_urdf/add_mjcf``
with the same link frames as our FK. URDF has no capsule, so a capsule becomes a cylinder plus two end spheres.
Inertias are approximate (uniform density over the primitives, solid-box inertia of the link's bounding extent);
they exist so that simulators accept the files, not for dynamics fidelity.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from adfg_warp.errors import HandSpecError
from adfg_warp.hands.spec import HandSpec, LinkSpec, Primitive
from adfg_warp.rotations import matrix_to_rpy, quat_to_matrix

DENSITY = 1000.0
"""Default density [kg/m³] for the approximate link masses."""
MIN_MASS = 1e-3
"""Lower bound on a link mass [kg] (links without primitives)."""


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _rpy(quat) -> str:
    return _fmt(matrix_to_rpy(quat_to_matrix(quat)))


def _primitive_volume(p: Primitive) -> float:
    r, h = p.size[0], p.size[1]
    if p.type == "sphere":
        return 4.0 / 3.0 * math.pi * r ** 3
    if p.type == "capsule":
        return 4.0 / 3.0 * math.pi * r ** 3 + math.pi * r * r * 2.0 * h
    return 8.0 * p.size[0] * p.size[1] * p.size[2]


def link_inertia(link: LinkSpec, density: float = DENSITY) -> tuple[float, np.ndarray, np.ndarray]:
    """Approximate ``(mass [kg], centre [3] [m], diagonal inertia [3] [kg m²])`` of a link from its primitives."""
    if not link.collision:
        return MIN_MASS, np.zeros(3), np.full(3, MIN_MASS * 1e-4)
    volumes = np.array([_primitive_volume(p) for p in link.collision])
    centres = np.array([p.xyz for p in link.collision], dtype=np.float64)
    mass = max(float(volumes.sum() * density), MIN_MASS)
    centre = (centres * volumes[:, None]).sum(0) / volumes.sum()
    lo = np.min([np.asarray(p.xyz) - max(p.size) - p.size[1] for p in link.collision], axis=0)
    hi = np.max([np.asarray(p.xyz) + max(p.size) + p.size[1] for p in link.collision], axis=0)
    ext = hi - lo
    inertia = mass / 12.0 * np.array([ext[1] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[1] ** 2])
    return mass, centre, np.maximum(inertia, 1e-9)


# --------------------------------------------------------------------------------------------------------------------
# URDF

def _urdf_geometries(p: Primitive):
    """``(xyz, quat, tag, attributes)`` URDF geometries of one primitive."""
    if p.type == "sphere":
        return [(p.xyz, p.quat, "sphere", {"radius": _fmt([p.size[0]])})]
    if p.type == "box":
        return [(p.xyz, p.quat, "box", {"size": _fmt(2.0 * np.asarray(p.size))})]
    r, h = p.size[0], p.size[1]
    rot = quat_to_matrix(p.quat)
    out = [(p.xyz, p.quat, "cylinder", {"radius": _fmt([r]), "length": _fmt([2.0 * h])})] if h > 0 else []
    for sign in (1.0, -1.0):
        centre = np.asarray(p.xyz) + rot @ np.array([0.0, 0.0, sign * h])
        out.append((centre, (0.0, 0.0, 0.0, 1.0), "sphere", {"radius": _fmt([r])}))
    return out


def to_urdf(spec: HandSpec, *, density: float = DENSITY) -> str:
    """URDF text of ``spec``; the root link is the URDF root (no world link), joints keep their names and limits."""
    robot = ET.Element("robot", name=spec.name)
    for link in spec.links:
        el = ET.SubElement(robot, "link", name=link.name)
        mass, centre, inertia = link_inertia(link, density)
        inertial = ET.SubElement(el, "inertial")
        ET.SubElement(inertial, "origin", xyz=_fmt(centre), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_fmt([mass]))
        ET.SubElement(inertial, "inertia", ixx=_fmt([inertia[0]]), iyy=_fmt([inertia[1]]), izz=_fmt([inertia[2]]),
                      ixy="0", ixz="0", iyz="0")
        for p in link.collision:
            for xyz, quat, tag, attrs in _urdf_geometries(p):
                for kind in ("visual", "collision"):
                    g = ET.SubElement(el, kind)
                    ET.SubElement(g, "origin", xyz=_fmt(xyz), rpy=_rpy(quat))
                    ET.SubElement(ET.SubElement(g, "geometry"), tag, **attrs)
    for j in spec.joints:
        el = ET.SubElement(robot, "joint", name=j.name, type=j.type)
        ET.SubElement(el, "parent", link=j.parent)
        ET.SubElement(el, "child", link=j.child)
        ET.SubElement(el, "origin", xyz=_fmt(j.xyz), rpy=_rpy(j.quat))
        if j.movable:
            ET.SubElement(el, "axis", xyz=_fmt(j.axis))
            ET.SubElement(el, "limit", lower=_fmt([j.lower]), upper=_fmt([j.upper]), effort="10", velocity="5")
        if j.mimic is not None:
            ET.SubElement(el, "mimic", joint=j.mimic.joint, multiplier=_fmt([j.mimic.scale]),
                          offset=_fmt([j.mimic.offset]))
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


# --------------------------------------------------------------------------------------------------------------------
# MJCF

def _wxyz(quat) -> str:
    x, y, z, w = quat
    return _fmt([w, x, y, z])


def to_mjcf(spec: HandSpec, *, free_root: bool = False, density: float = DENSITY) -> str:
    """MJCF text of ``spec`` (hinge/slide joints with ranges, native capsule/box/sphere geoms, mimic joints as joint
    equality constraints). ``free_root`` adds a free joint named ``root_free`` on the root body."""
    mujoco = ET.Element("mujoco", model=spec.name)
    ET.SubElement(mujoco, "compiler", angle="radian", autolimits="true")
    ET.SubElement(mujoco, "option", gravity="0 0 0")
    world = ET.SubElement(mujoco, "worldbody")
    bodies: dict[str, ET.Element] = {}

    def add_body(parent_el: ET.Element, link: LinkSpec, pos, quat) -> ET.Element:
        body = ET.SubElement(parent_el, "body", name=link.name, pos=_fmt(pos), quat=_wxyz(quat))
        mass, centre, inertia = link_inertia(link, density)
        ET.SubElement(body, "inertial", pos=_fmt(centre), mass=_fmt([mass]), diaginertia=_fmt(inertia))
        for i, p in enumerate(link.collision):
            size = {"sphere": p.size[:1], "capsule": p.size[:2], "box": p.size}[p.type]
            ET.SubElement(body, "geom", name=f"{link.name}_c{i}", type=p.type, size=_fmt(size), pos=_fmt(p.xyz),
                          quat=_wxyz(p.quat))
        bodies[link.name] = body
        return body

    root = add_body(world, spec.links[0], (0, 0, 0), (0, 0, 0, 1))
    if free_root:
        ET.SubElement(root, "freejoint", name="root_free")
    for j in spec.joints:
        body = add_body(bodies[j.parent], spec.link(j.child), j.xyz, j.quat)
        if j.movable:
            ET.SubElement(body, "joint", name=j.name, type="hinge" if j.type == "revolute" else "slide",
                          axis=_fmt(j.axis), range=_fmt([j.lower, j.upper]))
    mimics = [j for j in spec.joints if j.mimic is not None]
    if mimics:
        equality = ET.SubElement(mujoco, "equality")
        for j in mimics:
            ET.SubElement(equality, "joint", joint1=j.name, joint2=j.mimic.joint,
                          polycoef=_fmt([j.mimic.offset, j.mimic.scale, 0, 0, 0]))
    excludes = ET.SubElement(mujoco, "contact")
    for j in spec.joints:
        ET.SubElement(excludes, "exclude", body1=j.parent, body2=j.child)
    for a, b in spec.collision_ignore:
        ET.SubElement(excludes, "exclude", body1=a, body2=b)
    ET.indent(mujoco)
    return ET.tostring(mujoco, encoding="unicode") + "\n"


def export_hand(spec: HandSpec, path: str | Path, fmt: str | None = None, **options) -> Path:
    """Write ``spec`` to ``path`` as ``urdf`` or ``mjcf`` (default: from the suffix, ``.xml`` = MJCF)."""
    path = Path(path)
    fmt = (fmt or {".urdf": "urdf", ".xml": "mjcf", ".mjcf": "mjcf"}.get(path.suffix.lower(), "")).lower()
    if fmt not in ("urdf", "mjcf"):
        raise HandSpecError(f"{path}: export format {fmt or path.suffix!r} unknown; use --format urdf or mjcf")
    text = to_urdf(spec, **options) if fmt == "urdf" else to_mjcf(spec, **options)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path
