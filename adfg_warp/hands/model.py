"""``HandModel``: the static, flat ``wp.array`` form of a ``HandSpec`` (docs/conventions.md, "Hand model arrays").

Built once per hand and device; nothing here changes during optimization. Surface points are sampled on the collision
primitives (area-weighted, deterministic by seed), or taken from a link's explicit surface samples when the spec has
them. Every array also exists as a NumPy copy in ``HandModel.host`` (same names) for references and tests.
"""

from __future__ import annotations

import enum
import math

import numpy as np
import warp as wp

from adfg_warp.errors import HandSpecError
from adfg_warp.hands.spec import HandSpec, Primitive
from adfg_warp.kernels.fk import FK_CHAIN_MAX
from adfg_warp.rotations import quat_to_matrix


class JointType(enum.IntEnum):
    """Joint type codes of ``link_joint_type``."""

    FIXED = 0
    REVOLUTE = 1
    PRISMATIC = 2


class PrimType(enum.IntEnum):
    """Primitive type codes of ``prim_type``."""

    SPHERE = 0
    CAPSULE = 1
    BOX = 2


POINT_SETS = ("surface", "contact", "anchor_grasp", "anchor_func", "gf_start", "gf_end", "fa")
"""Names of the link-attached point sets every model has (each as ``<name>_link``, ``<name>_local`` [+ ``_normal``])."""


# --------------------------------------------------------------------------------------------------------------------
# Primitive geometry (NumPy, primitive frame)

def primitive_area(kind: str, size) -> float:
    """Surface area [m²] of a primitive given its conventions size vector."""
    r, h = float(size[0]), float(size[1])
    if kind == "sphere":
        return 4.0 * math.pi * r * r
    if kind == "capsule":
        return 4.0 * math.pi * r * r + 2.0 * math.pi * r * (2.0 * h)
    hx, hy, hz = (float(v) for v in size)
    return 8.0 * (hx * hy + hy * hz + hx * hz)


def primitive_sdf(kind: str, size, points: np.ndarray) -> np.ndarray:
    """Signed distance [m] of ``points [N, 3]`` (primitive frame) to a primitive; negative inside."""
    p = np.asarray(points, dtype=np.float64)
    if kind == "sphere":
        return np.linalg.norm(p, axis=1) - size[0]
    if kind == "capsule":
        z = np.clip(p[:, 2], -size[1], size[1])
        return np.linalg.norm(p - np.stack([0 * z, 0 * z, z], 1), axis=1) - size[0]
    d = np.abs(p) - np.asarray(size[:3], dtype=np.float64)
    outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
    inside = np.minimum(np.max(d, axis=1), 0.0)
    return outside + inside


def _unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def sample_primitive(kind: str, size, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` area-uniform points and outward normals on a primitive's surface (primitive frame)."""
    r, h = float(size[0]), float(size[1])
    if kind == "sphere":
        n = _unit_vectors(rng, count)
        return n * r, n
    if kind == "capsule":
        cyl_area, cap_area = 4.0 * math.pi * r * h, 4.0 * math.pi * r * r
        on_cyl = rng.random(count) < cyl_area / (cyl_area + cap_area)
        n = _unit_vectors(rng, count)
        theta = rng.random(count) * 2.0 * math.pi
        z = (rng.random(count) * 2.0 - 1.0) * h
        cyl_n = np.stack([np.cos(theta), np.sin(theta), np.zeros(count)], 1)
        cap_c = np.stack([np.zeros(count), np.zeros(count), np.where(n[:, 2] >= 0, h, -h)], 1)
        normals = np.where(on_cyl[:, None], cyl_n, n)
        points = np.where(on_cyl[:, None], cyl_n * r + np.stack([0 * z, 0 * z, z], 1), cap_c + n * r)
        return points, normals
    half = np.asarray(size[:3], dtype=np.float64)
    areas = np.array([half[1] * half[2], half[0] * half[2], half[0] * half[1]] * 2)
    face = rng.choice(6, size=count, p=areas / areas.sum())
    uv = rng.random((count, 3)) * 2.0 - 1.0
    points = uv * half
    normals = np.zeros((count, 3))
    axis = face % 3
    sign = np.where(face < 3, 1.0, -1.0)
    points[np.arange(count), axis] = sign * half[axis]
    normals[np.arange(count), axis] = sign
    return points, normals


def _largest_remainder(weights: np.ndarray, total: int, minimum: int) -> np.ndarray:
    counts = np.full(len(weights), minimum, dtype=np.int64)
    rest = total - counts.sum()
    if rest <= 0:
        return counts
    share = weights / weights.sum() * rest
    counts += np.floor(share).astype(np.int64)
    left = rest - int(np.floor(share).sum())
    order = np.argsort(-(share - np.floor(share)), kind="stable")
    counts[order[:left]] += 1
    return counts


def _prim_matrix(prim: Primitive) -> tuple[np.ndarray, np.ndarray]:
    return quat_to_matrix(prim.quat), np.asarray(prim.xyz, dtype=np.float64)


def sample_surface(spec: HandSpec, *, point_density: float | None = None, point_count: int | None = None,
                   seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface samples of a hand: ``(link [P] int32, local [P, 3], normal [P, 3])`` in link frames.

    Points are area-uniform on each primitive; a primitive with its own ``point_count`` gets exactly that many, the
    others share ``point_density`` [1/m²] or a ``point_count`` total (the spec's ``surface`` settings by default), at
    least ``min_per_primitive`` each; points lying inside another primitive
    of the same link (deeper than 0.1 mm) are dropped. Links with explicit surface samples use those instead.
    """
    rng = np.random.default_rng(seed)
    prims = [(li, p) for li, link in enumerate(spec.links) if link.surface_points is None for p in link.collision]
    density = spec.surface.density if point_density is None else float(point_density)
    count = spec.surface.count if point_count is None and point_density is None else point_count
    if density <= 0 or (count is not None and count <= 0):
        raise HandSpecError(f"{spec.source}: surface point density/count must be > 0 (got {density}, {count})")
    areas = np.array([primitive_area(p.type, p.size) for _, p in prims])
    minimum = spec.surface.min_per_primitive
    fixed = np.array([p.point_count is not None for _, p in prims], dtype=bool)
    counts = np.array([p.point_count or 0 for _, p in prims], dtype=np.int64)
    free = ~fixed
    if count is not None:
        if free.any():
            counts[free] = _largest_remainder(areas[free], max(int(count) - int(counts[fixed].sum()), 0), minimum)
    else:
        counts[free] = np.maximum(np.round(areas[free] * density).astype(np.int64), minimum)
    links, locals_, normals = [], [], []
    for (li, prim), n in zip(prims, counts):
        if n == 0:
            continue
        pts, nrm = sample_primitive(prim.type, prim.size, int(n), rng)
        rot, pos = _prim_matrix(prim)
        pts, nrm = pts @ rot.T + pos, nrm @ rot.T
        keep = np.ones(len(pts), dtype=bool)
        for other in spec.links[li].collision:
            if other is prim:
                continue
            orot, opos = _prim_matrix(other)
            keep &= primitive_sdf(other.type, other.size, (pts - opos) @ orot) > -1e-4
        links.append(np.full(int(keep.sum()), li, dtype=np.int32))
        locals_.append(pts[keep])
        normals.append(nrm[keep])
    for li, link in enumerate(spec.links):
        if link.surface_points is not None:
            links.append(np.full(len(link.surface_points), li, dtype=np.int32))
            locals_.append(np.asarray(link.surface_points, dtype=np.float64).reshape(-1, 3))
            normals.append(np.asarray(link.surface_normals, dtype=np.float64).reshape(-1, 3))
    if not links:
        return np.zeros(0, np.int32), np.zeros((0, 3)), np.zeros((0, 3))
    return np.concatenate(links), np.concatenate(locals_), np.concatenate(normals)


# --------------------------------------------------------------------------------------------------------------------
# Host arrays

def _collision_parent(spec: HandSpec, index: dict[str, int]) -> list[int]:
    """Per link, the nearest proper ancestor that has collision primitives (−1 if none)."""
    out = []
    for link in spec.links:
        parent = -1
        joint = spec.parent_joint(link.name)
        while joint is not None:
            candidate = spec.links[index[joint.parent]]
            if candidate.collision:
                parent = index[candidate.name]
                break
            joint = spec.parent_joint(candidate.name)
        out.append(parent)
    return out


def _rigid_body(spec: HandSpec, index: dict[str, int]) -> list[int]:
    """Per link, the link that starts its rigid body: climb fixed joints up to the first movable one (or the root)."""
    out = []
    for link in spec.links:
        name = link.name
        joint = spec.parent_joint(name)
        while joint is not None and not joint.movable:
            name = joint.parent
            joint = spec.parent_joint(name)
        out.append(index[name])
    return out


def build_host_arrays(spec: HandSpec, *, point_density: float | None = None, point_count: int | None = None,
                      seed: int = 0) -> dict[str, np.ndarray]:
    """All model arrays as NumPy (names as in docs/conventions.md plus the ``fk_chain_*`` tables of the FK kernel)."""
    index = {name: i for i, name in enumerate(spec.link_names)}
    dof_index = {name: i for i, name in enumerate(spec.dof_names)}
    L = len(spec.links)
    h: dict[str, np.ndarray] = {}
    h["link_parent"] = np.full(L, -1, dtype=np.int32)
    h["link_X_parent"] = np.tile(np.array([0, 0, 0, 0, 0, 0, 1], dtype=np.float32), (L, 1))
    h["link_joint_axis"] = np.tile(np.array([0, 0, 1], dtype=np.float32), (L, 1))
    h["link_joint_type"] = np.zeros(L, dtype=np.int32)
    h["link_dof"] = np.full(L, -1, dtype=np.int32)
    h["link_mimic_scale"] = np.ones(L, dtype=np.float32)
    h["link_mimic_offset"] = np.zeros(L, dtype=np.float32)
    for li, link in enumerate(spec.links[1:], start=1):
        joint = spec.parent_joint(link.name)
        h["link_parent"][li] = index[joint.parent]
        h["link_X_parent"][li] = [*joint.xyz, *joint.quat]
        h["link_joint_axis"][li] = joint.axis
        h["link_joint_type"][li] = {"fixed": JointType.FIXED, "revolute": JointType.REVOLUTE,
                                    "prismatic": JointType.PRISMATIC}[joint.type]
        if joint.mimic is not None:
            h["link_dof"][li] = dof_index[joint.mimic.joint]
            h["link_mimic_scale"][li] = joint.mimic.scale
            h["link_mimic_offset"][li] = joint.mimic.offset
        elif joint.movable:
            h["link_dof"][li] = dof_index[joint.name]
    dof_joints = [spec.joint(n) for n in spec.dof_names]
    h["joint_lower"] = np.array([j.lower for j in dof_joints], dtype=np.float32)
    h["joint_upper"] = np.array([j.upper for j in dof_joints], dtype=np.float32)
    h["dof_flex_sign"] = np.zeros(len(dof_joints), dtype=np.float32)
    for name, sign in spec.flexion:
        h["dof_flex_sign"][dof_index[name]] = sign

    # FK chain tables [L, D] (D = deepest chain, at least 1): step k = k-th joint below the root on the way to a link.
    paths = []
    for li in range(L):
        path, node = [], li
        while node > 0:
            path.append(node)
            node = int(h["link_parent"][node])
        paths.append(path[::-1])
    D = max(1, max(len(p) for p in paths))
    if D > FK_CHAIN_MAX:
        raise HandSpecError(f"{spec.source}: {D} joints between the root and a link; the FK kernel supports {FK_CHAIN_MAX}")
    chain = {"X": np.tile(np.array([0, 0, 0, 0, 0, 0, 1], np.float32), (L, D, 1)),
             "type": np.zeros((L, D), np.int32), "axis": np.tile(np.array([0, 0, 1], np.float32), (L, D, 1)),
             "dof": np.full((L, D), -1, np.int32), "scale": np.zeros((L, D), np.float32),
             "offset": np.zeros((L, D), np.float32)}
    for li, path in enumerate(paths):
        for k, node in enumerate(path):
            chain["X"][li, k] = h["link_X_parent"][node]
            chain["type"][li, k] = h["link_joint_type"][node]
            chain["axis"][li, k] = h["link_joint_axis"][node]
            chain["dof"][li, k] = h["link_dof"][node]
            movable = h["link_dof"][node] >= 0
            chain["scale"][li, k] = h["link_mimic_scale"][node] if movable else 0.0
            chain["offset"][li, k] = h["link_mimic_offset"][node] if movable else 0.0
    for key, value in chain.items():
        h[f"fk_chain_{key}"] = value

    # Point sets.
    h["surface_link"], h["surface_local"], h["surface_normal"] = (
        a.astype(dt) for a, dt in zip(sample_surface(spec, point_density=point_density, point_count=point_count, seed=seed),
                                      (np.int32, np.float32, np.float32)))

    def points(items, with_normal=False):
        link = np.array([index[p.link] for p in items], dtype=np.int32)
        local = np.array([p.xyz for p in items], dtype=np.float32).reshape(-1, 3)
        normal = np.array([p.normal for p in items], dtype=np.float32).reshape(-1, 3) if with_normal else None
        return link, local, normal

    h["contact_link"], h["contact_local"], h["contact_normal"] = points(spec.contacts, True)
    h["anchor_grasp_link"], h["anchor_grasp_local"], _ = points(spec.anchor_grasp)
    func = [p for f in spec.functional for p in f.anchors]
    h["anchor_func_link"], h["anchor_func_local"], _ = points(func)
    h["anchor_func_offsets"] = np.cumsum([0] + [len(f.anchors) for f in spec.functional]).astype(np.int32)
    gfs = [(fi, g) for fi, f in enumerate(spec.functional) for g in f.gf]
    h["gf_finger"] = np.array([fi for fi, _ in gfs], dtype=np.int32)
    h["gf_start_link"], h["gf_start_local"], _ = points([g.start for _, g in gfs])
    h["gf_end_link"], h["gf_end_local"], _ = points([g.end for _, g in gfs])
    h["fa_link"], h["fa_local"], h["fa_normal"] = points([f.fa for f in spec.functional], True)

    # Collision primitives and self-collision pairs.
    prims = [(li, p) for li, link in enumerate(spec.links) for p in link.collision]
    h["prim_link"] = np.array([li for li, _ in prims], dtype=np.int32)
    h["prim_type"] = np.array([{"sphere": PrimType.SPHERE, "capsule": PrimType.CAPSULE, "box": PrimType.BOX}[p.type]
                               for _, p in prims], dtype=np.int32)
    h["prim_X_link"] = np.array([[*p.xyz, *p.quat] for _, p in prims], dtype=np.float32).reshape(-1, 7)
    h["prim_size"] = np.array([p.size for _, p in prims], dtype=np.float32).reshape(-1, 3)
    cparent = _collision_parent(spec, index)
    body = _rigid_body(spec, index)
    ignore = {frozenset((index[a], index[b])) for a, b in spec.collision_ignore}
    pairs = []
    for i in range(len(prims)):
        for j in range(i + 1, len(prims)):
            a, b = body[prims[i][0]], body[prims[j][0]]
            # Links welded by fixed joints are one rigid body: no pair inside a body or between adjacent bodies.
            if (a == b or cparent[a] == b or cparent[b] == a
                    or frozenset((prims[i][0], prims[j][0])) in ignore or frozenset((a, b)) in ignore):
                continue
            pairs.append((i, j))
    h["prim_pair"] = np.array(pairs, dtype=np.int32).reshape(-1, 2)
    # Every point set grouped by link (CSR) for the FK gather adjoint.
    for name in POINT_SETS:
        link = h[f"{name}_link"]
        h[f"{name}_by_link"] = np.argsort(link, kind="stable").astype(np.int32)
        h[f"{name}_link_start"] = np.searchsorted(np.sort(link), np.arange(len(spec.links) + 1)).astype(np.int32)
    return h


_DTYPES = {"link_X_parent": wp.transform, "prim_X_link": wp.transform, "fk_chain_X": wp.transform,
           "link_joint_axis": wp.vec3, "fk_chain_axis": wp.vec3, "prim_size": wp.vec3, "prim_pair": wp.vec2i}


class HandModel:
    """Static hand arrays on one device. Build with :meth:`from_spec`.

    Attributes (Warp arrays, names and shapes per docs/conventions.md): ``link_parent [L]``, ``link_X_parent [L]``,
    ``link_joint_axis [L]``, ``link_joint_type [L]``, ``link_dof [L]``, ``link_mimic_scale/offset [L]``,
    ``joint_lower/upper [dof]``, ``dof_flex_sign [dof]`` (+1/−1 for inward-flexion joints, 0 otherwise), point sets
    ``<name>_link [P]``, ``<name>_local [P]`` (+ ``<name>_normal``, and ``<name>_by_link [P]`` /
    ``<name>_link_start [L + 1]``, see :meth:`point_groups`) for ``surface``, ``contact``, ``anchor_grasp``,
    ``anchor_func`` (+ ``anchor_func_offsets [F+1]``), the initialization axes ``gf_start``/``gf_end`` (one row per
    GF option, finger in ``gf_finger``) and ``fa`` (one per functional finger; ``fa_normal`` is the push direction),
    primitives ``prim_link/type/X_link/size [C]``, ``prim_pair [K]``, and ``fk_chain_*`` ``[L, D]``
    (root→link joint tables read by the FK kernel, ``D`` = the deepest chain).
    """

    def __init__(self, spec: HandSpec, host: dict[str, np.ndarray], device: str):
        self.spec = spec
        self.host = host
        self.device = device
        self.link_names = spec.link_names
        self.dof_names = spec.dof_names
        self.functional_fingers = [f.name for f in spec.functional]
        self.gf_names = [g.name for f in spec.functional for g in f.gf]
        self.link_count = len(spec.links)
        self.joint_count = sum(1 for j in spec.joints if j.movable)
        self.dof_count = spec.dof_count
        for name, value in host.items():
            dtype = _DTYPES.get(name, wp.vec3 if name.endswith(("_local", "_normal")) else wp.dtype_from_numpy(value.dtype))
            setattr(self, name, wp.array(value, dtype=dtype, device=device))

    @classmethod
    def from_spec(cls, spec: HandSpec, device: str = "cpu", *, point_density: float | None = None,
                  point_count: int | None = None, seed: int = 0) -> HandModel:
        """Flatten ``spec`` onto ``device``; surface points by ``point_density`` [1/m²] or ``point_count`` (defaults:
        the spec's ``surface`` settings), deterministic by ``seed``."""
        return cls(spec, build_host_arrays(spec, point_density=point_density, point_count=point_count, seed=seed), device)

    @property
    def q_width(self) -> int:
        """Columns of ``q``: 9 + dof."""
        return 9 + self.dof_count

    def point_count(self, name: str) -> int:
        """Number of points of a point set (see :data:`POINT_SETS`)."""
        return int(self.host[f"{name}_link"].shape[0])

    def has_normals(self, name: str) -> bool:
        return f"{name}_normal" in self.host

    def point_set(self, name: str) -> tuple[wp.array, wp.array, wp.array | None]:
        """``(link [P] int32, local [P] vec3, normal [P] vec3 | None)`` of a point set."""
        if name not in POINT_SETS:
            raise HandSpecError(f"hand {self.spec.name!r}: unknown point set {name!r}; known: {', '.join(POINT_SETS)}")
        return getattr(self, f"{name}_link"), getattr(self, f"{name}_local"), getattr(self, f"{name}_normal", None)

    def point_groups(self, name: str) -> tuple[wp.array, wp.array]:
        """``(order [P], start [L + 1])``: point indices of a point set sorted by link (stable) and where each link's
        run starts, for gathering per link (``kernels/fk.py: fk_points_adjoint``)."""
        return getattr(self, f"{name}_by_link"), getattr(self, f"{name}_link_start")

    def dof_index(self, joint: str) -> int:
        """Index of an independent joint in the dof vector (column ``9 + index`` of ``q``)."""
        try:
            return self.dof_names.index(joint)
        except ValueError:
            raise HandSpecError(f"hand {self.spec.name!r}: {joint!r} is not an independent joint; "
                                f"joints: {', '.join(self.dof_names)}") from None
