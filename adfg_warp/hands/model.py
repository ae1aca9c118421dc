"""``HandModel``: the static, flat ``wp.array`` form of a ``HandSpec`` (docs/conventions.md, "Hand model arrays").

Built once per hand and device; nothing here changes during optimization. :func:`build_host_arrays` is the hand's one
host form (NumPy, same names as the fields); ``HandModel.from_spec`` puts it on a device and keeps it as
``HandModel.host``; the USD converter's ``HandArrays`` and the torch FK are derived from it. Surface points are
sampled on the collision primitives (``hands/sampling.py``), or taken from a link's explicit surface samples.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import warp as wp

from adfg_warp.errors import HandSpecError
from adfg_warp.hands import layout
from adfg_warp.hands.sampling import sample_surface
from adfg_warp.hands.spec import HandSpec
from adfg_warp.kernels.enums import JointType, PrimType
from adfg_warp.kernels.fk import FK_CHAIN_MAX

__all__ = ["POINT_SETS", "HandModel", "JointType", "PrimType", "build_host_arrays", "link_joint_names"]

POINT_SETS = ("surface", "contact", "anchor_grasp", "anchor_func", "gf_start", "gf_end", "fa")
"""Names of the link-attached point sets every model has (each as ``<name>_link``, ``<name>_local`` [+ ``_normal``])."""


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
    """The hand's one host form: every :class:`HandModel` array as NumPy, by field name (float32 / int32; the
    ``fk_chain_*`` tables of the FK kernel included). ``HandModel.from_spec`` puts these on a device, the USD
    converter's ``HandArrays`` and the torch FK read them."""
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
        h["link_joint_type"][li] = JointType[joint.type.upper()]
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
        raise HandSpecError(f"{spec.source}: {D} joints between the root and a link; "
                            f"the FK kernel supports {FK_CHAIN_MAX}")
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
    surface = sample_surface(spec, point_density=point_density, point_count=point_count, seed=seed)
    h["surface_link"], h["surface_local"], h["surface_normal"] = (
        a.astype(dt) for a, dt in zip(surface, (np.int32, np.float32, np.float32)))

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
    h["prim_type"] = np.array([PrimType[p.type.upper()] for _, p in prims], dtype=np.int32)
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


def link_joint_names(spec: HandSpec) -> tuple[str, ...]:
    """Name of the joint that moves each link (``""`` for the root), in link order."""
    names = [""] * len(spec.links)
    for li, link in enumerate(spec.link_names[1:], start=1):
        joint = spec.parent_joint(link)
        names[li] = joint.name if joint is not None else ""
    return tuple(names)


_WP_DTYPES = {"link_X_parent": wp.transform, "prim_X_link": wp.transform, "fk_chain_X": wp.transform,
              "link_joint_axis": wp.vec3, "fk_chain_axis": wp.vec3, "prim_size": wp.vec3, "prim_pair": wp.vec2i}


def _wp_dtype(name: str, value: np.ndarray):
    return _WP_DTYPES.get(name, wp.vec3 if name.endswith(("_local", "_normal")) else wp.dtype_from_numpy(value.dtype))


@dataclass(eq=False)
class HandModel:
    """Static hand arrays on one device (``L`` links, ``D`` independent joints, ``C`` collision primitives, ``P`` points
    of a point set, ``F`` functional fingers, ``K`` self-collision pairs, ``S`` the deepest root→link chain). Build
    with :meth:`from_spec`. Frames: link frames, metres, quaternions (x, y, z, w) inside ``wp.transform``."""

    spec: HandSpec
    """The spec the arrays were built from."""
    device: str
    """Warp device alias the arrays live on."""
    host: dict[str, np.ndarray]
    """:func:`build_host_arrays` of the spec: a NumPy copy of every array field below, by field name."""
    link_names: list[str]
    """Link names in topological order (parent before child), length L."""
    link_joint_names: tuple[str, ...]
    """Name of the joint that moves each link (``""`` for the root), length L."""
    dof_names: list[str]
    """Independent joint names (the columns ``q[:, 9:]``), length D."""
    functional_fingers: list[str]
    """Functional finger names, length F."""
    gf_names: list[str]
    """GF option names, one per ``gf_start``/``gf_end`` row."""
    link_count: int
    """Number of links L."""
    joint_count: int
    """Number of movable joints (independent and mimic)."""
    dof_count: int
    """Number of independent joints D."""

    link_parent: wp.array
    """Parent link index, shape [L], int32 (−1 for the root)."""
    link_X_parent: wp.array
    """Joint origin in the parent link frame (identity for the root), shape [L], transform."""
    link_joint_axis: wp.array
    """Joint axis in the joint frame (unit), shape [L], vec3."""
    link_joint_type: wp.array
    """:class:`JointType` of the joint that moves each link, shape [L], int32."""
    link_dof: wp.array
    """Index into the dof vector of the joint (its leader for a mimic joint), shape [L], int32 (−1 when fixed)."""
    link_mimic_scale: wp.array
    """Joint displacement = scale · q[dof] + offset, shape [L], float32 (1 for independent joints)."""
    link_mimic_offset: wp.array
    """Mimic offset [rad or m], shape [L], float32."""
    joint_lower: wp.array
    """Lower limit per dof [rad or m], shape [D], float32."""
    joint_upper: wp.array
    """Upper limit per dof [rad or m], shape [D], float32."""
    dof_flex_sign: wp.array
    """Inward-flexion sign per dof (+1 / −1 closes the hand, 0 = not a flexion joint), shape [D], float32."""

    fk_chain_X: wp.array
    """Step k of the root→link chain of each link: joint origin in its parent frame, shape [L, S], transform
    (identity padding)."""
    fk_chain_type: wp.array
    """:class:`JointType` per chain step, shape [L, S], int32 (FIXED padding)."""
    fk_chain_axis: wp.array
    """Joint axis per chain step, shape [L, S], vec3."""
    fk_chain_dof: wp.array
    """Dof index per chain step, shape [L, S], int32 (−1 for fixed steps and padding)."""
    fk_chain_scale: wp.array
    """Mimic scale per chain step, shape [L, S], float32 (0 for fixed steps and padding)."""
    fk_chain_offset: wp.array
    """Mimic offset [rad or m] per chain step, shape [L, S], float32."""

    surface_link: wp.array
    """Link of each surface sample, shape [P], int32."""
    surface_local: wp.array
    """Surface samples on the collision primitives, in the link frame [m], shape [P], vec3."""
    surface_normal: wp.array
    """Outward unit normals of the surface samples (link frame), shape [P], vec3."""
    contact_link: wp.array
    """Link of each force-closure contact candidate, shape [P], int32."""
    contact_local: wp.array
    """Contact candidates in the link frame [m], shape [P], vec3."""
    contact_normal: wp.array
    """Inward unit normals of the contact candidates (friction-cone axes, link frame), shape [P], vec3."""
    anchor_grasp_link: wp.array
    """Link of each grasp anchor (A_H_G), shape [P], int32."""
    anchor_grasp_local: wp.array
    """Grasp anchors in the link frame [m], shape [P], vec3."""
    anchor_func_link: wp.array
    """Link of each functional anchor (A_H_F), shape [P], int32."""
    anchor_func_local: wp.array
    """Functional anchors in the link frame [m], shape [P], vec3 (grouped by finger)."""
    anchor_func_offsets: wp.array
    """CSR offsets of each functional finger's anchors, shape [F + 1], int32."""
    gf_finger: wp.array
    """Functional finger of each GF option, shape [G], int32."""
    gf_start_link: wp.array
    """Link of the start (grasp centre) of each GF option, shape [G], int32."""
    gf_start_local: wp.array
    """GF start points in the link frame [m], shape [G], vec3."""
    gf_end_link: wp.array
    """Link of the end (functional contact) of each GF option, shape [G], int32."""
    gf_end_local: wp.array
    """GF end points in the link frame [m], shape [G], vec3."""
    fa_link: wp.array
    """Link of each functional finger's FA point, shape [F], int32."""
    fa_local: wp.array
    """FA points in the link frame [m], shape [F], vec3."""
    fa_normal: wp.array
    """FA push directions (unit, link frame), shape [F], vec3."""

    prim_link: wp.array
    """Link of each collision primitive, shape [C], int32."""
    prim_type: wp.array
    """:class:`PrimType` of each primitive, shape [C], int32."""
    prim_X_link: wp.array
    """Primitive frame in its link frame, shape [C], transform."""
    prim_size: wp.array
    """SPHERE ``(r, 0, 0)``, CAPSULE ``(r, half_height, 0)`` along local z, BOX half extents [m], shape [C], vec3."""
    prim_pair: wp.array
    """Primitive pairs ``(i, j)``, i < j, checked for self-penetration, shape [K], vec2i (same rigid body, adjacent
    bodies and the spec's ignore pairs left out)."""

    surface_by_link: wp.array
    """Surface-sample indices sorted by link (stable), shape [P], int32; see :meth:`point_groups`."""
    surface_link_start: wp.array
    """Where each link's run starts in ``surface_by_link``, shape [L + 1], int32."""
    contact_by_link: wp.array
    """``contact`` indices sorted by link, shape [P], int32."""
    contact_link_start: wp.array
    """Run starts of ``contact_by_link``, shape [L + 1], int32."""
    anchor_grasp_by_link: wp.array
    """``anchor_grasp`` indices sorted by link, shape [P], int32."""
    anchor_grasp_link_start: wp.array
    """Run starts of ``anchor_grasp_by_link``, shape [L + 1], int32."""
    anchor_func_by_link: wp.array
    """``anchor_func`` indices sorted by link, shape [P], int32."""
    anchor_func_link_start: wp.array
    """Run starts of ``anchor_func_by_link``, shape [L + 1], int32."""
    gf_start_by_link: wp.array
    """``gf_start`` indices sorted by link, shape [G], int32."""
    gf_start_link_start: wp.array
    """Run starts of ``gf_start_by_link``, shape [L + 1], int32."""
    gf_end_by_link: wp.array
    """``gf_end`` indices sorted by link, shape [G], int32."""
    gf_end_link_start: wp.array
    """Run starts of ``gf_end_by_link``, shape [L + 1], int32."""
    fa_by_link: wp.array
    """``fa`` indices sorted by link, shape [F], int32."""
    fa_link_start: wp.array
    """Run starts of ``fa_by_link``, shape [L + 1], int32."""

    @classmethod
    def array_names(cls) -> tuple[str, ...]:
        """Names of the ``wp.array`` fields (= the keys of :func:`build_host_arrays`)."""
        return tuple(f.name for f in fields(cls) if f.type in ("wp.array", wp.array))

    @classmethod
    def from_host(cls, spec: HandSpec, host: dict[str, np.ndarray], device: str = "cpu") -> HandModel:
        """Put the host form ``host`` (:func:`build_host_arrays` of ``spec``) on ``device``."""
        names = cls.array_names()
        if set(host) != set(names):
            raise HandSpecError(f"hand {spec.name!r}: host arrays {sorted(set(host) ^ set(names))} do not match the "
                                "HandModel fields; build them with adfg_warp.hands.model.build_host_arrays")
        arrays = {name: wp.array(host[name], dtype=_wp_dtype(name, host[name]), device=device) for name in names}
        return cls(spec=spec, device=device, host=host, link_names=spec.link_names,
                   link_joint_names=link_joint_names(spec), dof_names=spec.dof_names,
                   functional_fingers=[f.name for f in spec.functional],
                   gf_names=[g.name for f in spec.functional for g in f.gf], link_count=len(spec.links),
                   joint_count=sum(1 for j in spec.joints if j.movable), dof_count=spec.dof_count, **arrays)

    @classmethod
    def from_spec(cls, spec: HandSpec, device: str = "cpu", *, point_density: float | None = None,
                  point_count: int | None = None, seed: int = 0) -> HandModel:
        """Flatten ``spec`` onto ``device``; surface points by ``point_density`` [1/m²] or ``point_count`` (defaults:
        the spec's ``surface`` settings), deterministic by ``seed``."""
        host = build_host_arrays(spec, point_density=point_density, point_count=point_count, seed=seed)
        return cls.from_host(spec, host, device)

    @property
    def q_width(self) -> int:
        """Columns of ``q``: 9 + dof."""
        return layout.q_width(self.dof_count)

    def point_count(self, name: str) -> int:
        """Number of points of a point set (see :data:`POINT_SETS`)."""
        return int(self.host[f"{name}_link"].shape[0])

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
