"""Hand-spec YAML mapping → :class:`~adfg_warp.hands.spec_types.HandSpec`, with every check: typed fields, the
kinematic tree (topological order, one parent per link, no cycles) and the cross references of the named sets.
Every problem raises :class:`HandSpecError` naming the file and the element (schema: docs/hands.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from adfg_warp.errors import HandSpecError
from adfg_warp.hands.spec_types import (
    JOINT_TYPES,
    PRIM_TYPES,
    FunctionalFinger,
    GFAxis,
    HandSpec,
    Interop,
    JointSpec,
    LinkPoint,
    LinkSpec,
    Mimic,
    Primitive,
    Quat,
    SurfaceSampling,
    Vec3,
)
from adfg_warp.kernels.fk import FK_CHAIN_MAX
from adfg_warp.rotations import quat_from_rpy


class _Reader:
    """Typed field access that names the file and the element in every error."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, message: str) -> HandSpecError:
        return HandSpecError(f"{self.source}: {where}: {message}")

    def mapping(self, value: Any, where: str, allowed: set[str] | None = None) -> dict:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(where, f"expected a mapping, got {type(value).__name__}")
        if allowed is not None:
            unknown = sorted(set(value) - allowed)
            if unknown:
                raise self.fail(where, f"unknown key(s) {', '.join(map(repr, unknown))}; "
                                       f"allowed: {', '.join(sorted(allowed))}")
        return value

    def seq(self, value: Any, where: str) -> list:
        if value is None:
            return []
        if not isinstance(value, (list, tuple)):
            raise self.fail(where, f"expected a list, got {type(value).__name__}")
        return list(value)

    def number(self, value: Any, where: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
            raise self.fail(where, f"expected a finite number, got {value!r}")
        return float(value)

    def vec(self, value: Any, where: str, n: int) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise self.fail(where, f"expected a list of {n} numbers, got {value!r}")
        return tuple(self.number(v, f"{where}[{i}]") for i, v in enumerate(value))

    def unit(self, value: Any, where: str) -> Vec3:
        v = np.asarray(self.vec(value, where, 3))
        norm = float(np.linalg.norm(v))
        if norm < 1e-9:
            raise self.fail(where, "direction has zero length; give a non-zero vector")
        return tuple(float(c) for c in v / norm)

    def string(self, value: Any, where: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(where, f"expected a non-empty string, got {value!r}")
        return value

    def orientation(self, data: dict, where: str) -> Quat:
        if "quat" in data and "rpy" in data:
            raise self.fail(where, "give either quat (x, y, z, w) or rpy, not both")
        if "quat" in data:
            q = np.asarray(self.vec(data["quat"], f"{where}.quat", 4))
            norm = float(np.linalg.norm(q))
            if norm < 1e-9:
                raise self.fail(f"{where}.quat", "quaternion has zero length")
            return tuple(float(c) for c in q / norm)
        if "rpy" in data:
            return quat_from_rpy(self.vec(data["rpy"], f"{where}.rpy", 3))
        return (0.0, 0.0, 0.0, 1.0)

    def point(self, data: Any, where: str, *, normal_key: str | None = None, need_normal: bool = False) -> LinkPoint:
        keys = {"link", "xyz"} | ({normal_key} if normal_key else set())
        data = self.mapping(data, where, keys)
        if "link" not in data or "xyz" not in data:
            raise self.fail(where, "a point needs 'link' and 'xyz'")
        normal = None
        if normal_key and normal_key in data:
            normal = self.unit(data[normal_key], f"{where}.{normal_key}")
        elif need_normal:
            raise self.fail(where, f"missing {normal_key!r} (a unit vector in the link frame)")
        return LinkPoint(self.string(data["link"], f"{where}.link"), self.vec(data["xyz"], f"{where}.xyz", 3), normal)


_SIZE_NAMES = {"sphere": "radius", "capsule": "radius, half_height", "box": "half extents hx, hy, hz"}


def _primitive(r: _Reader, data: Any, where: str) -> Primitive:
    data = r.mapping(data, where, {"type", "size", "xyz", "quat", "rpy", "points"})
    kind = data.get("type")
    if kind not in PRIM_TYPES:
        raise r.fail(f"{where}.type", f"unknown primitive type {kind!r}; use one of {', '.join(PRIM_TYPES)}")
    need = {"sphere": 1, "capsule": 2, "box": 3}[kind]
    size = r.seq(data.get("size"), f"{where}.size")
    if len(size) != need:
        raise r.fail(f"{where}.size", f"a {kind} needs {need} size value(s) "
                     f"({_SIZE_NAMES[kind]}) [m], got {size!r}")
    values = [r.number(v, f"{where}.size[{i}]") for i, v in enumerate(size)]
    if kind == "capsule":
        if values[0] <= 0 or values[1] < 0:
            raise r.fail(f"{where}.size", f"capsule radius must be > 0 and half_height >= 0, got {values}")
    elif any(v <= 0 for v in values):
        raise r.fail(f"{where}.size", f"{kind} sizes must be > 0 [m], got {values}")
    values += [0.0] * (3 - need)
    count = None
    if data.get("points") is not None:
        count = r.number(data["points"], f"{where}.points")
        if count < 0 or count != int(count):
            raise r.fail(f"{where}.points", f"expected a point count >= 0, got {data['points']!r}")
        count = int(count)
    return Primitive(kind, tuple(values), r.vec(data.get("xyz", [0, 0, 0]), f"{where}.xyz", 3),
                     r.orientation(data, where),
                     count)


def _link(r: _Reader, name: str, data: Any) -> LinkSpec:
    where = f"links.{name}"
    data = r.mapping(data, where, {"collision", "surface"})
    collision = r.seq(data.get("collision"), f"{where}.collision")
    prims = tuple(_primitive(r, p, f"{where}.collision[{i}]") for i, p in enumerate(collision))
    points = normals = None
    if "surface" in data:
        surf = r.mapping(data["surface"], f"{where}.surface", {"points", "normals"})
        pts = r.seq(surf.get("points"), f"{where}.surface.points")
        nrm = r.seq(surf.get("normals"), f"{where}.surface.normals")
        if len(pts) != len(nrm):
            raise r.fail(f"{where}.surface", f"{len(pts)} points but {len(nrm)} normals; give one normal per point")
        points = tuple(r.vec(p, f"{where}.surface.points[{i}]", 3) for i, p in enumerate(pts))
        normals = tuple(r.unit(n, f"{where}.surface.normals[{i}]") for i, n in enumerate(nrm))
    return LinkSpec(name, prims, points, normals)


def _joint(r: _Reader, index: int, data: Any) -> JointSpec:
    data = r.mapping(data, f"joints[{index}]",
                     {"name", "type", "parent", "child", "xyz", "quat", "rpy", "axis", "limits", "mimic"})
    name = r.string(data.get("name"), f"joints[{index}].name")
    where = f"joint {name!r}"
    kind = data.get("type", "revolute")
    if kind not in JOINT_TYPES:
        raise r.fail(f"{where}.type", f"unknown joint type {kind!r}; use one of {', '.join(JOINT_TYPES)}")
    lower = upper = 0.0
    if kind != "fixed":
        if "limits" not in data:
            raise r.fail(where, "a movable joint needs limits: [lower, upper] [rad or m]")
        lower, upper = r.vec(data["limits"], f"{where}.limits", 2)
        if lower > upper:
            raise r.fail(f"{where}.limits", f"lower {lower} > upper {upper}; swap them")
    mimic = None
    if data.get("mimic") is not None:
        if kind == "fixed":
            raise r.fail(f"{where}.mimic", "a fixed joint cannot mimic another joint")
        m = r.mapping(data["mimic"], f"{where}.mimic", {"joint", "scale", "offset"})
        mimic = Mimic(r.string(m.get("joint"), f"{where}.mimic.joint"),
                      r.number(m.get("scale", 1.0), f"{where}.mimic.scale"),
                      r.number(m.get("offset", 0.0), f"{where}.mimic.offset"))
    axis = r.unit(data["axis"], f"{where}.axis") if "axis" in data else (0.0, 0.0, 1.0)
    return JointSpec(name, kind, r.string(data.get("parent"), f"{where}.parent"),
                     r.string(data.get("child"), f"{where}.child"),
                     r.vec(data.get("xyz", [0, 0, 0]), f"{where}.xyz", 3), r.orientation(data, where), axis,
                     lower, upper, mimic)


_TOP_KEYS = {"name", "description", "root", "links", "joints", "surface", "collision_ignore", "anchors",
             "functional", "contacts", "flexion", "interop", "synthesis"}


def spec_from_dict(data: dict, *, source: str = "<memory>") -> HandSpec:
    """Build and validate a :class:`HandSpec` from its YAML mapping (schema in ``docs/hands.md``)."""
    r = _Reader(source)
    data = r.mapping(data, "top level", _TOP_KEYS)
    name = r.string(data.get("name"), "name")
    root = r.string(data.get("root"), "root")
    links_data = r.mapping(data.get("links"), "links")
    links = {n: _link(r, n, d) for n, d in links_data.items()}
    joints = [_joint(r, i, d) for i, d in enumerate(r.seq(data.get("joints"), "joints"))]

    surf = r.mapping(data.get("surface"), "surface", {"density", "count", "min_per_primitive"})
    sampling = SurfaceSampling(
        density=r.number(surf.get("density", SurfaceSampling.density), "surface.density"),
        count=None if surf.get("count") is None else int(r.number(surf["count"], "surface.count")),
        min_per_primitive=int(r.number(surf.get("min_per_primitive", SurfaceSampling.min_per_primitive),
                                       "surface.min_per_primitive")),
    )
    if sampling.density <= 0 or (sampling.count is not None and sampling.count <= 0) or sampling.min_per_primitive < 0:
        raise r.fail("surface", "density and count must be > 0, min_per_primitive >= 0")

    ignore = []
    for i, pair in enumerate(r.seq(data.get("collision_ignore"), "collision_ignore")):
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise r.fail(f"collision_ignore[{i}]", f"expected a pair of link names, got {pair!r}")
        ignore.append((r.string(pair[0], f"collision_ignore[{i}][0]"), r.string(pair[1], f"collision_ignore[{i}][1]")))

    anchors = r.mapping(data.get("anchors"), "anchors", {"grasp"})
    anchor_grasp = tuple(r.point(p, f"anchors.grasp[{i}]")
                         for i, p in enumerate(r.seq(anchors.get("grasp"), "anchors.grasp")))

    functional = []
    for fname, fdata in r.mapping(data.get("functional"), "functional").items():
        where = f"functional.{fname}"
        fdata = r.mapping(fdata, where, {"anchors", "gf", "fa"})
        f_anchors = tuple(r.point(p, f"{where}.anchors[{i}]")
                          for i, p in enumerate(r.seq(fdata.get("anchors"), f"{where}.anchors")))
        if not f_anchors:
            raise r.fail(f"{where}.anchors", "a functional finger needs at least one anchor point")
        gfs = []
        for i, g in enumerate(r.seq(fdata.get("gf"), f"{where}.gf")):
            g = r.mapping(g, f"{where}.gf[{i}]", {"name", "from", "to"})
            if "from" not in g or "to" not in g:
                raise r.fail(f"{where}.gf[{i}]", "a GF axis needs 'from' (grasp centre) and 'to' (functional contact)")
            gfs.append(GFAxis(str(g.get("name", f"{fname}_{i}")), r.point(g["from"], f"{where}.gf[{i}].from"),
                              r.point(g["to"], f"{where}.gf[{i}].to")))
        if not gfs:
            raise r.fail(f"{where}.gf", "a functional finger needs at least one GF axis")
        if "fa" not in fdata:
            raise r.fail(where, "missing 'fa': {link, xyz, dir} (force-application axis)")
        fa = r.point(fdata["fa"], f"{where}.fa", normal_key="dir", need_normal=True)
        functional.append(FunctionalFinger(str(fname), f_anchors, tuple(gfs), fa))

    contacts = tuple(r.point(p, f"contacts[{i}]", normal_key="normal", need_normal=True)
                     for i, p in enumerate(r.seq(data.get("contacts"), "contacts")))
    flexion = []
    for jname, sign in r.mapping(data.get("flexion"), "flexion").items():
        s = r.number(sign, f"flexion.{jname}")
        if s not in (1.0, -1.0):
            raise r.fail(f"flexion.{jname}", f"sign must be +1 or -1, got {sign!r}")
        flexion.append((str(jname), s))

    spec = _assemble(r, name, root, links, joints)
    spec = HandSpec(name=name, root=root, links=spec[0], joints=spec[1], surface=sampling,
                    collision_ignore=tuple(ignore),
                    anchor_grasp=anchor_grasp, functional=tuple(functional), contacts=contacts, flexion=tuple(flexion),
                    interop=_interop(r, data.get("interop")), synthesis=r.mapping(data.get("synthesis"), "synthesis"),
                    source=source,
                    description=str(data.get("description", "")))
    validate(spec)
    return spec


def _interop(r: _Reader, data: Any) -> tuple[Interop, ...]:
    """The ``interop:`` section: per export format, the tool's hand name, root pose, joint map, flips, link map."""
    out = []
    for fmt, d in r.mapping(data, "interop").items():
        where = f"interop.{fmt}"
        d = r.mapping(d, where, {"hand", "root", "joints", "flip", "links"})
        root = r.mapping(d.get("root"), f"{where}.root", {"xyz", "quat", "rpy"})
        joints = r.mapping(d.get("joints"), f"{where}.joints")
        if not joints:
            raise r.fail(f"{where}.joints", "list the tool's joints in its order: {tool name: our joint name}")
        pairs = tuple((str(k), r.string(v, f"{where}.joints.{k}")) for k, v in joints.items())
        links = tuple((str(k), r.string(v, f"{where}.links.{k}"))
                      for k, v in r.mapping(d.get("links"), f"{where}.links").items())
        flip = tuple(r.string(v, f"{where}.flip[{i}]") for i, v in enumerate(r.seq(d.get("flip"), f"{where}.flip")))
        xyz = r.vec(root.get("xyz", [0, 0, 0]), f"{where}.root.xyz", 3)
        out.append(Interop(str(fmt), r.string(d.get("hand"), f"{where}.hand"), xyz,
                           r.orientation(root, f"{where}.root"), pairs, flip, links))
    return tuple(out)


def _assemble(r: _Reader, name: str, root: str, links: dict[str, LinkSpec], joints: list[JointSpec]):
    """Order links topologically from ``root``; detect unknown links, double parents, cycles and unreachable links."""
    if root not in links:
        raise r.fail("root", f"root link {root!r} is not in links ({', '.join(links) or 'none'})")
    by_child: dict[str, JointSpec] = {}
    names = set()
    for j in joints:
        if j.name in names:
            raise r.fail(f"joint {j.name!r}", "duplicate joint name")
        names.add(j.name)
        for role in ("parent", "child"):
            link = getattr(j, role)
            if link not in links:
                raise r.fail(f"joint {j.name!r}.{role}", f"unknown link {link!r}; add it under links: or fix the name")
        if j.child == root:
            raise r.fail(f"joint {j.name!r}.child", f"the root link {root!r} cannot be a joint's child")
        if j.child in by_child:
            raise r.fail(f"joint {j.name!r}.child",
                         f"link {j.child!r} already has parent joint {by_child[j.child].name!r} "
                         "(a kinematic tree allows one parent per link)")
        by_child[j.child] = j
    children: dict[str, list[JointSpec]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    order, ordered_joints, stack, seen = [], [], [root], set()
    while stack:  # depth-first, YAML order
        link = stack.pop()
        if link in seen:
            raise r.fail(f"link {link!r}", "kinematic cycle")
        seen.add(link)
        order.append(links[link])
        if link != root:
            ordered_joints.append(by_child[link])
        stack.extend(j.child for j in reversed(children.get(link, [])))
    unreachable = [n for n in links if n not in seen]
    if unreachable:
        raise r.fail(f"link {unreachable[0]!r}", f"not connected to the root {root!r} (a cycle or a missing joint); "
                     f"unreachable: {', '.join(unreachable)}")
    return tuple(order), tuple(ordered_joints)


def validate(spec: HandSpec) -> None:
    """Cross-reference checks on an assembled spec (link/joint names of every named set, mimic targets, depth)."""
    r = _Reader(spec.source)
    link_names = set(spec.link_names)
    joints = {j.name: j for j in spec.joints}

    def check_link(link: str, where: str) -> None:
        if link not in link_names:
            raise r.fail(where, f"unknown link {link!r}; known links: {', '.join(spec.link_names)}")

    for j in spec.joints:
        if j.mimic is not None:
            target = joints.get(j.mimic.joint)
            if target is None or not target.movable:
                raise r.fail(f"joint {j.name!r}.mimic.joint", f"{j.mimic.joint!r} is not a movable joint of this hand")
            if target.mimic is not None:
                raise r.fail(f"joint {j.name!r}.mimic.joint",
                             f"{j.mimic.joint!r} is itself a mimic joint; couple to an independent joint")
    for a, b in spec.collision_ignore:
        check_link(a, "collision_ignore")
        check_link(b, "collision_ignore")
    for i, p in enumerate(spec.anchor_grasp):
        check_link(p.link, f"anchors.grasp[{i}].link")
    for f in spec.functional:
        for i, p in enumerate(f.anchors):
            check_link(p.link, f"functional.{f.name}.anchors[{i}].link")
        for g in f.gf:
            check_link(g.start.link, f"functional.{f.name}.gf.{g.name}.from.link")
            check_link(g.end.link, f"functional.{f.name}.gf.{g.name}.to.link")
        check_link(f.fa.link, f"functional.{f.name}.fa.link")
    for i, p in enumerate(spec.contacts):
        check_link(p.link, f"contacts[{i}].link")
    dofs = set(spec.dof_names)
    for jname, _ in spec.flexion:
        if jname not in dofs:
            raise r.fail(f"flexion.{jname}",
                         f"not an independent movable joint; independent joints: {', '.join(spec.dof_names)}")
    joint_names = {j.name for j in spec.joints if j.movable}
    for conv in spec.interop:
        ours = [n for _, n in conv.joints]
        for n in ours + list(conv.flip):
            if n not in joint_names:
                raise r.fail(f"interop.{conv.format}",
                             f"unknown joint {n!r}; movable joints: {', '.join(sorted(joint_names))}")
        if len(set(ours)) != len(ours):
            raise r.fail(f"interop.{conv.format}.joints", "a joint of ours is mapped twice")
        for _, n in conv.links:
            check_link(n, f"interop.{conv.format}.links")
    for link in spec.links:
        depth, name = 0, link.name
        while name != spec.root:
            name = spec.parent_joint(name).parent
            depth += 1
        if depth > FK_CHAIN_MAX:
            raise r.fail(f"link {link.name!r}", f"{depth} joints below the root; the FK kernel supports {FK_CHAIN_MAX}")
