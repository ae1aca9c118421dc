"""Import a ``HandSpec`` from any URDF or MJCF file plus a small YAML naming anchors, contacts, flexion joints, axes.

The anchor YAML uses the named-set keys of a hand spec (``name``, ``root``, ``anchors``, ``functional``,
``contacts``, ``flexion``, ``collision_ignore``, ``surface``), with points in the *file's* link/body frames, and an
optional ``importer:`` block::

    importer:
      strip_prefix: "robot0:"      # removed from every link/joint name
      geom_groups: [4]             # MJCF: collision geoms by group (default: contype|conaffinity != 0)
      surface: primitives          # or "mesh": sample surface points on the link meshes (trimesh)
      mesh_points_per_link: 64     # with surface: mesh
      meshes: capsule              # how a collision mesh becomes a primitive: capsule | box | skip

MJCF is compiled by MuJoCo itself (defaults, classes, includes resolved); URDF is parsed directly. Primitive
geoms map to primitives (cylinder → capsule of the same length and radius, ellipsoid → sphere of its largest radius),
collision meshes are fitted with a capsule (principal axis, enclosing radius). Unknown joint types, missing meshes and
anchors naming missing links raise :class:`HandSpecError` naming the file and the element.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from adfg_warp.errors import HandSpecError
from adfg_warp.hands.spec import HandSpec, spec_from_dict
from adfg_warp.rotations import matrix_to_quat, quat_from_rpy, quat_to_matrix

_SET_KEYS = ("anchors", "functional", "contacts", "flexion", "collision_ignore", "surface")
_IMPORTER_KEYS = {"strip_prefix", "geom_groups", "surface", "mesh_points_per_link", "meshes"}


def fit_capsule(vertices: np.ndarray) -> tuple[list[float], list[float], list[float]]:
    """Enclosing capsule of a vertex cloud: ``(size [r, half_height, 0], xyz, quat)`` with the segment along the
    principal axis (the primitive's local z)."""
    v = np.asarray(vertices, dtype=np.float64)
    mean = v.mean(0)
    _, _, vt = np.linalg.svd(v - mean, full_matrices=False)
    u = (v - mean) @ vt.T  # principal-frame coordinates
    mid_perp = 0.5 * (u[:, 1:].max(0) + u[:, 1:].min(0))
    centre = mean + vt[1:].T @ mid_perp
    axis = vt[0] / np.linalg.norm(vt[0])
    t = (v - centre) @ axis
    radial = np.linalg.norm((v - centre) - np.outer(t, axis), axis=1)
    radius = max(float(radial.max()), 1e-4)
    mid = 0.5 * (t.max() + t.min())
    # smallest half height whose end caps still enclose every vertex at this radius
    half = max(float(np.max(np.abs(t - mid) - np.sqrt(np.maximum(radius ** 2 - radial ** 2, 0.0)))), 0.0)
    z = np.array([0.0, 0.0, 1.0])
    x = np.cross(axis, z) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = x - axis * (x @ axis)
    x /= np.linalg.norm(x)
    rot = np.stack([x, np.cross(axis, x), axis], axis=1)
    quat = matrix_to_quat(rot, arithmetic="scalar")
    return [radius, half, 0.0], [float(c) for c in centre + mid * axis], [float(v) for v in quat]


def fit_box(vertices: np.ndarray) -> tuple[list[float], list[float], list[float]]:
    """Axis-aligned enclosing box of a vertex cloud: ``(half extents, centre, identity quat)``."""
    v = np.asarray(vertices, dtype=np.float64)
    lo, hi = v.min(0), v.max(0)
    return [float(max(c, 1e-4)) for c in (hi - lo) / 2], [float(c) for c in (hi + lo) / 2], [0.0, 0.0, 0.0, 1.0]


def read_anchor_yaml(anchors: str | Path | dict | None) -> tuple[dict, str]:
    """The anchor YAML as a mapping and the name errors use for it (``{}`` when there is none)."""
    if anchors is None:
        return {}, "<no anchors>"
    if isinstance(anchors, dict):
        return anchors, "<anchors>"
    path = Path(anchors)
    if not path.is_file():
        raise HandSpecError(f"{path}: anchor YAML not found")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise HandSpecError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise HandSpecError(f"{path}: expected a YAML mapping")
    return data, str(path)


class _Links:
    """Accumulates links/joints in the anchor-YAML naming with per-link frame shifts (MJCF joint anchors)."""

    def __init__(self):
        self.links: dict[str, dict] = {}
        self.joints: list[dict] = []
        self.shift: dict[str, np.ndarray] = {}
        self.meshes: dict[str, list[np.ndarray]] = {}
        self.excludes: list[tuple[str, str]] = []  # the file's own contact exclusions (MJCF <exclude>)
        self.warnings: list[str] = []  # zero-mass links, joints without limits

    def add_primitive(self, link: str, kind: str, size, xyz, quat):
        n = {"sphere": 1, "capsule": 2, "box": 3}[kind]
        self.links[link].setdefault("collision", []).append(
            {"type": kind, "size": [float(s) for s in size[:n]], "xyz": [float(c) for c in xyz],
             "quat": [float(c) for c in quat]})

    def add_mesh_primitive(self, link: str, verts: np.ndarray, mode: str, where: str):
        if mode == "skip":
            return
        if mode not in ("capsule", "box"):
            raise HandSpecError(f"{where}: importer.meshes must be capsule, box or skip, got {mode!r}")
        size, xyz, quat = (fit_capsule if mode == "capsule" else fit_box)(verts)
        self.add_primitive(link, mode, size, xyz, quat)


def _shift_points(data: dict, shift: dict[str, np.ndarray]) -> dict:
    """Move anchor points given in file body frames into link frames (which sit at the joint anchors)."""

    def fix(p):
        if isinstance(p, dict) and "link" in p and "xyz" in p and p["link"] in shift:
            p = dict(p)
            p["xyz"] = [float(c) for c in np.asarray(p["xyz"], dtype=np.float64) - shift[p["link"]]]
        return p

    out = dict(data)
    if "anchors" in out and isinstance(out["anchors"], dict):
        out["anchors"] = {k: [fix(p) for p in v] for k, v in out["anchors"].items()}
    if "contacts" in out:
        out["contacts"] = [fix(p) for p in out["contacts"]]
    if "functional" in out and isinstance(out["functional"], dict):
        fun = {}
        for name, f in out["functional"].items():
            f = dict(f)
            f["anchors"] = [fix(p) for p in f.get("anchors", [])]
            f["gf"] = [{**g, "from": fix(g.get("from")), "to": fix(g.get("to"))} for g in f.get("gf", [])]
            if "fa" in f:
                f["fa"] = fix(f["fa"])
            fun[name] = f
        out["functional"] = fun
    return out


def _sample_mesh_surface(links: _Links, count: int, seed: int) -> None:
    import trimesh

    for i, (link, parts) in enumerate(sorted(links.meshes.items())):
        verts, faces, offset = [], [], 0
        for v, f in parts:
            verts.append(v)
            faces.append(f + offset)
            offset += len(v)
        mesh = trimesh.Trimesh(np.concatenate(verts), np.concatenate(faces), process=False)
        points, face = trimesh.sample.sample_surface(mesh, count, seed=seed + i)
        links.links[link]["surface"] = {"points": np.asarray(points).tolist(),
                                        "normals": np.asarray(mesh.face_normals[face]).tolist()}


def _finish(links: _Links, root: str, data: dict, source: str, name: str, seed: int, options: dict,
            auto: bool) -> HandSpec:
    """The spec from the collected links/joints and the anchor YAML's sets; with ``auto`` the sets the YAML leaves
    out are derived (:mod:`adfg_warp.hands.auto_anchors`) and its warnings added to ``links.warnings``."""
    if options.get("surface", "primitives") == "mesh":
        _sample_mesh_surface(links, int(options.get("mesh_points_per_link", 64)), seed)
    elif options.get("surface", "primitives") != "primitives":
        raise HandSpecError(f"{source}: importer.surface must be 'primitives' or 'mesh', got {options['surface']!r}")
    sets = _shift_points({k: data[k] for k in _SET_KEYS if k in data}, links.shift)
    spec_data = {"name": name, "root": root, "links": links.links, "joints": links.joints, **sets}
    if "description" in data:
        spec_data["description"] = data["description"]
    if auto:
        from adfg_warp.hands.auto_anchors import derive_sets

        bare = {k: v for k, v in spec_data.items() if k not in _SET_KEYS or k == "surface"}
        derived, warnings = derive_sets(spec_from_dict(bare, source=source), file_excludes=tuple(links.excludes),
                                        seed=seed)
        links.warnings += warnings
        spec_data = {**derived, **spec_data}  # what the anchor YAML gives wins, key by key
    return spec_from_dict(spec_data, source=source)


def _prefix_stripper(prefix: str):
    """``name → name`` without the leading ``prefix`` (the importer's ``strip_prefix`` option)."""
    def strip(name: str) -> str:
        return name[len(prefix):] if prefix and name.startswith(prefix) else name
    return strip


def _import_mjcf(path: Path, data: dict, anchor_source: str, seed: int, auto: bool, warnings: list) -> HandSpec:
    import mujoco

    options = data.get("importer", {}) or {}
    strip = _prefix_stripper(options.get("strip_prefix", ""))
    try:
        m = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # MuJoCo raises ValueError naming the missing mesh/file
        raise HandSpecError(f"{path}: MuJoCo cannot load it: {str(exc).splitlines()[0]}") from None
    names = [strip(m.body(i).name) for i in range(m.nbody)]
    root = data.get("root")
    if root is None:
        root = next((names[i] for i in range(1, m.nbody) if m.body_parentid[i] == 0), None)
    if root not in names:
        raise HandSpecError(f"{anchor_source}: root: body {root!r} not in {path}; bodies: {', '.join(names[1:])}")
    root_id = names.index(root)
    in_tree = {root_id}
    for b in range(root_id + 1, m.nbody):
        if m.body_parentid[b] in in_tree:
            in_tree.add(b)
    out = _Links()
    out.warnings = warnings
    groups = options.get("geom_groups")
    mesh_mode = options.get("meshes", "capsule")
    for b in sorted(in_tree):
        link = names[b]
        out.links[link] = {}
        jids = [j for j in range(m.njnt) if m.jnt_bodyid[j] == b]
        shift = np.zeros(3)
        if b != root_id:  # the root's own joints (wrist, free joint) are replaced by the grasp's wrist pose
            parent = names[m.body_parentid[b]]
            if len(jids) > 1:
                raise HandSpecError(f"{path}: body {link!r} has {len(jids)} joints; the importer needs one joint "
                                    "per body (split the body in the MJCF)")
            body_rot = quat_to_matrix(np.roll(m.body_quat[b], -1))
            pos = m.body_pos[b] - out.shift.get(parent, np.zeros(3))
            joint: dict[str, Any] = {"parent": parent, "child": link}
            if not jids:
                joint.update(name=f"{link}_fixed", type="fixed")
            else:
                j = jids[0]
                jtype = int(m.jnt_type[j])
                jname = strip(m.joint(j).name) or f"{link}_joint"
                kinds = {int(mujoco.mjtJoint.mjJNT_HINGE): "revolute", int(mujoco.mjtJoint.mjJNT_SLIDE): "prismatic"}
                if jtype not in kinds:
                    raise HandSpecError(f"{path}: joint {jname!r}: unsupported joint type "
                                        f"{mujoco.mjtJoint(jtype).name}; hands need hinge or slide joints below the "
                                        "root")
                shift = np.asarray(m.jnt_pos[j], dtype=np.float64)
                pos = pos + body_rot @ shift
                if not m.jnt_limited[j]:
                    out.warnings.append(f"{path}: joint {jname!r} has no limits; imported as [-pi, pi] (give it a "
                                        "range, or the optimizer may bend it anywhere)")
                lo, hi = (m.jnt_range[j] if m.jnt_limited[j] else (-math.pi, math.pi))
                joint.update(name=jname, type=kinds[jtype], axis=[float(c) for c in m.jnt_axis[j]],
                             limits=[float(lo), float(hi)])
            joint.update(xyz=[float(c) for c in pos], quat=[float(c) for c in np.roll(m.body_quat[b], -1)])
            out.joints.append(joint)
        out.shift[link] = shift
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != b:
                continue
            gtype = int(m.geom_type[g])
            xyz = np.asarray(m.geom_pos[g], dtype=np.float64) - shift
            quat = np.roll(m.geom_quat[g], -1)
            if gtype == int(mujoco.mjtGeom.mjGEOM_MESH):  # keep for surface sampling, whatever its group
                mid = m.geom_dataid[g]
                v = m.mesh_vert[m.mesh_vertadr[mid]: m.mesh_vertadr[mid] + m.mesh_vertnum[mid]].astype(np.float64)
                f = m.mesh_face[m.mesh_faceadr[mid]: m.mesh_faceadr[mid] + m.mesh_facenum[mid]].astype(np.int64)
                v_link = v @ quat_to_matrix(quat).T + xyz
                out.meshes.setdefault(link, []).append((v_link, f))
            if groups is not None:
                collides = m.geom_group[g] in groups
            else:
                collides = (m.geom_contype[g] | m.geom_conaffinity[g]) != 0
            if not collides:
                continue
            size = m.geom_size[g]
            where = f"{path}: geom {m.geom(g).name or g!r} of body {link!r}"
            if gtype == int(mujoco.mjtGeom.mjGEOM_SPHERE):
                out.add_primitive(link, "sphere", size, xyz, quat)
            elif gtype in (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER)):
                cap = size[0] if gtype == int(mujoco.mjtGeom.mjGEOM_CYLINDER) else 0
                out.add_primitive(link, "capsule", [size[0], max(size[1] - cap, 0)], xyz, quat)
            elif gtype == int(mujoco.mjtGeom.mjGEOM_BOX):
                out.add_primitive(link, "box", size, xyz, quat)
            elif gtype == int(mujoco.mjtGeom.mjGEOM_ELLIPSOID):
                out.add_primitive(link, "sphere", [float(max(size))], xyz, quat)
            elif gtype == int(mujoco.mjtGeom.mjGEOM_MESH):
                out.add_mesh_primitive(link, out.meshes[link][-1][0], mesh_mode, where)
            # planes and height fields are not hand geometry: skipped
    for b in sorted(in_tree):
        if m.body_mass[b] <= 0 and out.links[names[b]].get("collision"):
            out.warnings.append(f"{path}: body {names[b]!r} has zero mass; the validation simulation needs one")
    for sig in m.exclude_signature[: m.nexclude]:
        b1, b2 = int(sig) >> 16, int(sig) & 0xFFFF
        if b1 in in_tree and b2 in in_tree:
            out.excludes.append((names[b1], names[b2]))
    _mimic_from_equalities(m, out, strip)
    name = data.get("name") or path.stem
    return _finish(out, root, data, f"{path} + {anchor_source}", name, seed, options, auto)


def _mimic_from_equalities(m, out: _Links, strip) -> None:
    import mujoco

    by_name = {j["name"]: j for j in out.joints}
    for e in range(m.neq):
        if int(m.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT) or m.eq_obj2id[e] < 0:
            continue
        j1, j2 = strip(m.joint(m.eq_obj1id[e]).name), strip(m.joint(m.eq_obj2id[e]).name)
        poly = m.eq_data[e][:5]
        if j1 in by_name and j2 in by_name and np.allclose(poly[2:], 0):
            by_name[j1]["mimic"] = {"joint": j2, "scale": float(poly[1]), "offset": float(poly[0])}


def _vec(text: str | None, default, where: str, n: int = 3) -> np.ndarray:
    if text is None:
        return np.asarray(default, dtype=np.float64)
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise HandSpecError(f"{where}: expected {n} numbers, got {text!r}") from None
    if len(values) != n:
        raise HandSpecError(f"{where}: expected {n} numbers, got {text!r}")
    return np.asarray(values)


def _origin(el, where: str) -> tuple[np.ndarray, list[float]]:
    origin = el.find("origin") if el is not None else None
    if origin is None:
        return np.zeros(3), [0.0, 0.0, 0.0, 1.0]
    xyz = _vec(origin.get("xyz"), [0, 0, 0], f"{where}.origin.xyz")
    rpy = _vec(origin.get("rpy"), [0, 0, 0], f"{where}.origin.rpy")
    return xyz, list(quat_from_rpy(rpy))


def _resolve_mesh(filename: str, base: Path) -> Path:
    if filename.startswith("package://"):
        filename = filename[len("package://"):].split("/", 1)[-1]
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    p = Path(filename)
    return p if p.is_absolute() else base / p


def _import_urdf(path: Path, data: dict, anchor_source: str, seed: int, auto: bool, warnings: list) -> HandSpec:
    import trimesh

    options = data.get("importer", {}) or {}
    strip = _prefix_stripper(options.get("strip_prefix", ""))
    mesh_mode = options.get("meshes", "capsule")
    try:
        robot = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise HandSpecError(f"{path}: not valid XML ({exc})") from None
    out = _Links()
    out.warnings = warnings
    for link in robot.findall("link"):
        name = strip(link.get("name", ""))
        out.links[name] = {}
        out.shift[name] = np.zeros(3)
        mass = link.find("inertial/mass")
        if link.findall("collision") and (mass is None or float(mass.get("value", 0.0)) <= 0):
            out.warnings.append(f"{path}: link {name!r} has no mass; the validation simulation needs one")
        for c, col in enumerate(link.findall("collision")):
            where = f"{path}: link {name!r} collision[{c}]"
            xyz, quat = _origin(col, where)
            geom = col.find("geometry")
            shape = geom[0] if geom is not None and len(geom) else None
            if shape is None:
                raise HandSpecError(f"{where}: no geometry")
            if shape.tag == "box":
                out.add_primitive(name, "box", _vec(shape.get("size"), None, f"{where}.box.size") / 2, xyz, quat)
            elif shape.tag == "sphere":
                out.add_primitive(name, "sphere", [float(shape.get("radius"))], xyz, quat)
            elif shape.tag in ("cylinder", "capsule"):
                r, length = float(shape.get("radius")), float(shape.get("length"))
                half = length / 2 - (r if shape.tag == "cylinder" else 0.0)
                out.add_primitive(name, "capsule", [r, max(half, 0.0)], xyz, quat)
            elif shape.tag == "mesh":
                file = _resolve_mesh(shape.get("filename", ""), path.parent)
                if not file.is_file():
                    raise HandSpecError(f"{where}: mesh file {shape.get('filename')!r} not found (looked at {file})")
                mesh = trimesh.load(file, force="mesh", process=False)
                scale = _vec(shape.get("scale"), [1, 1, 1], f"{where}.mesh.scale")
                verts = np.asarray(mesh.vertices, dtype=np.float64) * scale
                verts = verts @ quat_to_matrix(quat).T + xyz
                out.meshes.setdefault(name, []).append((verts, np.asarray(mesh.faces, dtype=np.int64)))
                out.add_mesh_primitive(name, verts, mesh_mode, where)
            else:
                raise HandSpecError(f"{where}: unknown geometry <{shape.tag}>; use box, sphere, cylinder or mesh")
    kinds = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic", "fixed": "fixed"}
    for joint in robot.findall("joint"):
        jname = strip(joint.get("name", ""))
        where = f"{path}: joint {jname!r}"
        jtype = joint.get("type")
        if jtype not in kinds:
            raise HandSpecError(f"{where}: unsupported joint type {jtype!r}; hands need revolute, continuous, "
                                "prismatic or fixed joints (the wrist pose is the grasp's free 6-DoF)")
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            raise HandSpecError(f"{where}: needs <parent link=...> and <child link=...>")
        xyz, quat = _origin(joint, where)
        entry: dict[str, Any] = {"name": jname, "type": kinds[jtype], "parent": strip(parent.get("link", "")),
                                 "child": strip(child.get("link", "")), "xyz": xyz.tolist(), "quat": quat}
        if jtype != "fixed":
            axis = joint.find("axis")
            entry["axis"] = _vec(axis.get("xyz") if axis is not None else None, [1, 0, 0], f"{where}.axis").tolist()
            limit = joint.find("limit")
            if jtype == "continuous" or limit is None:
                entry["limits"] = [-math.pi, math.pi]
                out.warnings.append(f"{where}: no limits; imported as [-pi, pi] (give it a range, or the optimizer "
                                    "may bend it anywhere)")
            else:
                entry["limits"] = [float(limit.get("lower", 0.0)), float(limit.get("upper", 0.0))]
            mimic = joint.find("mimic")
            if mimic is not None:
                entry["mimic"] = {"joint": strip(mimic.get("joint", "")), "scale": float(mimic.get("multiplier", 1.0)),
                                  "offset": float(mimic.get("offset", 0.0))}
        out.joints.append(entry)
    children = {j["child"] for j in out.joints}
    root = data.get("root") or next((n for n in out.links if n not in children), None)
    if root not in out.links:
        raise HandSpecError(f"{anchor_source}: root: link {root!r} not in {path}; links: {', '.join(out.links)}")
    # keep only the subtree of the root
    keep, frontier = {root}, [root]
    while frontier:
        node = frontier.pop()
        for j in out.joints:
            if j["parent"] == node and j["child"] not in keep:
                keep.add(j["child"])
                frontier.append(j["child"])
    out.links = {n: v for n, v in out.links.items() if n in keep}
    out.joints = [j for j in out.joints if j["child"] in keep and j["parent"] in keep]
    out.meshes = {n: v for n, v in out.meshes.items() if n in keep}
    name = data.get("name") or path.stem
    return _finish(out, root, data, f"{path} + {anchor_source}", name, seed, options, auto)


def _rederive(path: Path, data: dict, anchor_source: str, seed: int, warnings: list) -> HandSpec:
    """A hand spec YAML with its named sets replaced by derived ones (the anchor YAML's sets still win)."""
    from adfg_warp.hands.spec import load_hand_spec, spec_to_dict

    spec_data = spec_to_dict(load_hand_spec(path))
    out = _Links()
    out.warnings = warnings
    out.links = spec_data["links"]
    out.joints = spec_data["joints"]
    surface = {"surface": spec_data["surface"]} if "surface" not in data else {}
    name = data.get("name") or spec_data["name"]
    data = {**surface, "description": spec_data["description"], **data}
    return _finish(out, spec_data["root"], data, f"{path} + {anchor_source}", name, seed, {}, True)


def import_hand(path: str | Path, anchors: str | Path | dict | None = None, *, seed: int = 0,
                auto_anchors: bool = False, warnings: list[str] | None = None) -> HandSpec:
    """Build a validated :class:`HandSpec` from a URDF (``.urdf``) or MJCF (``.xml``/``.mjcf``) file and an anchor
    YAML (path or mapping; see the module docstring). ``seed`` drives mesh surface sampling. ``auto_anchors``:
    derive every named set the YAML does not give from the geometry (:mod:`adfg_warp.hands.auto_anchors`).
    ``warnings`` (a list) receives what looked suspicious: zero-mass links, joints without limits, misplaced
    primitives."""
    warnings = [] if warnings is None else warnings
    path = Path(path)
    if not path.is_file():
        raise HandSpecError(f"{path}: hand description file not found")
    data, anchor_source = read_anchor_yaml(anchors)
    unknown = set(data) - set(_SET_KEYS) - {"name", "root", "description", "importer"}
    if unknown:
        raise HandSpecError(f"{anchor_source}: unknown key(s) {', '.join(sorted(unknown))}; allowed: name, root, "
                            f"description, importer, {', '.join(_SET_KEYS)}")
    bad = set(data.get("importer", {}) or {}) - _IMPORTER_KEYS
    if bad:
        raise HandSpecError(f"{anchor_source}: importer: unknown key(s) {', '.join(sorted(bad))}; allowed: "
                            f"{', '.join(sorted(_IMPORTER_KEYS))}")
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml") and auto_anchors:  # a spec whose named sets are derived anew
        return _rederive(path, data, anchor_source, seed, warnings)
    if suffix == ".urdf":
        return _import_urdf(path, data, anchor_source, seed, auto_anchors, warnings)
    if suffix in (".xml", ".mjcf"):
        return _import_mjcf(path, data, anchor_source, seed, auto_anchors, warnings)
    raise HandSpecError(f"{path}: unknown hand format {suffix!r}; use a .urdf or an MJCF .xml file (or a spec .yaml "
                        "with --auto-anchors)")
