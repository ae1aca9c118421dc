"""USD conversion: hands (from the project's own hand arrays) and objects (labelled meshes) as UsdPhysics assets.

The stages written here load through Newton's ``ModelBuilder.add_usd``:

* a hand is one articulation: ``UsdPhysics.ArticulationRootAPI`` on the hand prim, one rigid body per link
  (``RigidBodyAPI`` + ``MassAPI``, flat under ``<hand>/links``, posed at the rest configuration ``q = 0``), the
  spec's collision primitives (capsule / box / sphere) as ``CollisionAPI`` children of their link, one
  ``PhysicsRevoluteJoint`` per movable joint with limits and an angular drive, ``NewtonMimicAPI`` on coupled joints.
  USD angles are degrees, so limits, drive targets and drive gains are authored per degree (Newton converts back).
* an object is one free rigid body of 1 kg whose collider is the triangle mesh itself
  (``physics:approximation = "none"``): Newton's collision pipeline collides primitives against every triangle,
  so a concave handle stays concave (nothing is hulled). Per-face part labels ride along as ``adfg:faceLabel``.

Stages are Z-up, metres, kilograms. Writing is deterministic (same input, same bytes).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from adfg_warp.errors import AssetError, HandSpecError
from adfg_warp import rotations
from adfg_warp.rotations import quat_between, quat_from_axis_angle, quat_mul, quat_to_matrix, tf_mul

try:  # pxr is a hard dependency (usd-core); import lazily-failing so the message is clear
    from pxr import Gf, Sdf, Usd, UsdGeom, UsdPhysics, Vt
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError("adfg_warp.usd needs usd-core: pip install 'usd-core>=25.5'") from exc

# Joint types of the hand arrays (values of adfg_warp.hands JointType; docs/conventions.md).
JOINT_FIXED = 0
JOINT_REVOLUTE = 1
JOINT_PRISMATIC = 2
# Primitive types of the hand arrays (PrimType in docs/conventions.md).
PRIM_SPHERE = 0
PRIM_CAPSULE = 1
PRIM_BOX = 2

_DEG = 180.0 / np.pi


@dataclass(frozen=True)
class HandArrays:
    """Host (NumPy) copy of the hand-model arrays the converter and the validator need.

    Field names and meanings follow ``HandModel`` in docs/conventions.md; transforms are ``[p(3), q(4)]`` with
    quaternions in ``(x, y, z, w)`` order, in metres.
    """

    name: str
    """Hand name, a valid USD identifier (e.g. ``"shadow"``)."""
    link_names: tuple[str, ...]
    """Link names in topological order, length ``link_count``."""
    joint_names: tuple[str, ...]
    """Name of the joint that moves each link (``""`` for the root), length ``link_count``."""
    dof_names: tuple[str, ...]
    """Independent joint names, length ``dof_count``."""
    link_parent: np.ndarray
    """Parent link index, shape [L], int32 (−1 for the root)."""
    link_X_parent: np.ndarray
    """Joint origin in the parent link frame, shape [L, 7] (p [m], q xyzw)."""
    link_joint_axis: np.ndarray
    """Joint axis in the joint frame, shape [L, 3] (unit)."""
    link_joint_type: np.ndarray
    """Joint type per link (FIXED = 0, REVOLUTE = 1, PRISMATIC = 2), shape [L], int32."""
    link_dof: np.ndarray
    """Index into the dof vector, shape [L], int32 (−1 when fixed)."""
    link_mimic_scale: np.ndarray
    """angle = scale · q[dof] + offset, shape [L]."""
    link_mimic_offset: np.ndarray
    """Mimic offset [rad], shape [L]."""
    joint_lower: np.ndarray
    """Lower limit per dof [rad], shape [D]."""
    joint_upper: np.ndarray
    """Upper limit per dof [rad], shape [D]."""
    prim_link: np.ndarray
    """Link of each collision primitive, shape [C], int32."""
    prim_type: np.ndarray
    """Primitive type (SPHERE = 0, CAPSULE = 1, BOX = 2), shape [C], int32."""
    prim_X_link: np.ndarray
    """Primitive frame in its link frame, shape [C, 7]."""
    prim_size: np.ndarray
    """SPHERE (r, 0, 0), CAPSULE (r, half_height, 0) along local z, BOX half extents [m], shape [C, 3]."""
    flexion_dof: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Inward-flexion sign per dof (+1 / −1 closes the hand, 0 = not a flexion joint), shape [D] (may be empty)."""

    @property
    def link_count(self) -> int:
        return len(self.link_names)

    @property
    def dof_count(self) -> int:
        return len(self.dof_names)

    def is_mimic(self, link: int) -> bool:
        """True when the joint of ``link`` follows its dof with a scale or offset other than (1, 0) or when
        another link with a lower index already owns the same dof."""
        dof = int(self.link_dof[link])
        if dof < 0:
            return False
        owner = self.dof_owner(dof)
        return owner != link

    def dof_owner(self, dof: int) -> int:
        """The link whose joint *is* dof ``dof`` (scale 1, offset 0; first such link)."""
        candidates = [l for l in range(self.link_count) if int(self.link_dof[l]) == dof]
        for l in candidates:
            if abs(self.link_mimic_scale[l] - 1.0) < 1e-12 and abs(self.link_mimic_offset[l]) < 1e-12:
                return l
        if not candidates:
            raise HandSpecError(f"hand {self.name!r}: dof {dof} ({self.dof_names[dof]}) is moved by no link")
        return candidates[0]

    def validate(self) -> None:
        """Raise :class:`HandSpecError` when shapes or indices are inconsistent."""
        L, D, C = self.link_count, self.dof_count, len(self.prim_link)
        checks = {
            "joint_names": (len(self.joint_names), L),
            "link_parent": (self.link_parent.shape, (L,)),
            "link_X_parent": (self.link_X_parent.shape, (L, 7)),
            "link_joint_axis": (self.link_joint_axis.shape, (L, 3)),
            "link_joint_type": (self.link_joint_type.shape, (L,)),
            "link_dof": (self.link_dof.shape, (L,)),
            "joint_lower": (self.joint_lower.shape, (D,)),
            "joint_upper": (self.joint_upper.shape, (D,)),
            "prim_type": (self.prim_type.shape, (C,)),
            "prim_X_link": (self.prim_X_link.shape, (C, 7)),
            "prim_size": (self.prim_size.shape, (C, 3)),
        }
        for name, (got, want) in checks.items():
            if got != want:
                raise HandSpecError(f"hand {self.name!r}: {name} has shape {got}, expected {want}")
        for l in range(L):
            parent = int(self.link_parent[l])
            if l == 0 and parent != -1:
                raise HandSpecError(f"hand {self.name!r}: link 0 ({self.link_names[0]}) must be the root (parent −1)")
            if l > 0 and not 0 <= parent < l:
                raise HandSpecError(
                    f"hand {self.name!r}: link {self.link_names[l]} has parent {parent}; links must be in "
                    "topological order (parent before child)")
        if np.any(self.link_joint_type == JOINT_PRISMATIC):
            raise HandSpecError(f"hand {self.name!r}: prismatic joints are not supported by the USD converter yet")


# ----------------------------------------------------------------------------------------------------------------
# Host forward kinematics.

def matrix_to_quat(matrix) -> np.ndarray:
    """:func:`adfg_warp.rotations.matrix_to_quat` with the arithmetic the converter's stored results were made with
    (``"scalar"``); adfg_warp/validation imports it from here."""
    return rotations.matrix_to_quat(matrix, arithmetic="scalar")


def hand_link_poses(hand: HandArrays, dof_q: np.ndarray | None = None) -> np.ndarray:
    """Forward kinematics on the host: link frames in the root frame, shape [L, 7], for dof angles ``dof_q`` [D]
    (zeros when ``None``). Mimic joints follow ``scale · q + offset``."""
    q = np.zeros(hand.dof_count) if dof_q is None else np.asarray(dof_q, dtype=np.float64)
    poses = np.zeros((hand.link_count, 7))
    poses[0] = hand.link_X_parent[0]
    for l in range(1, hand.link_count):
        X = tf_mul(poses[int(hand.link_parent[l])], hand.link_X_parent[l])
        if int(hand.link_joint_type[l]) == JOINT_REVOLUTE:
            angle = hand.link_mimic_scale[l] * q[int(hand.link_dof[l])] + hand.link_mimic_offset[l]
            X = tf_mul(X, np.concatenate([np.zeros(3), quat_from_axis_angle(hand.link_joint_axis[l], angle)]))
        poses[l] = X
    return poses


# ----------------------------------------------------------------------------------------------------------------
# Mass properties of the collision primitives (uniform density).

def _primitive_mass_inertia(ptype: int, size: np.ndarray, density: float) -> tuple[float, np.ndarray]:
    """Mass [kg] and inertia tensor about the primitive's centre in its own frame [kg m²]."""
    if ptype == PRIM_SPHERE:
        r = size[0]
        m = density * 4.0 / 3.0 * np.pi * r**3
        return m, np.eye(3) * 0.4 * m * r * r
    if ptype == PRIM_CAPSULE:
        r, hh = size[0], size[1]
        h = 2.0 * hh
        mc = density * np.pi * r * r * h
        ms = density * 4.0 / 3.0 * np.pi * r**3
        izz = mc * r * r / 2.0 + ms * 0.4 * r * r
        ixx = mc * (h * h / 12.0 + r * r / 4.0) + ms * (0.4 * r * r + h * h / 4.0 + 3.0 * h * r / 8.0)
        return mc + ms, np.diag([ixx, ixx, izz])
    if ptype == PRIM_BOX:
        a, b, c = 2.0 * size
        m = density * a * b * c
        return m, np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * m / 12.0
    raise HandSpecError(f"prim_type {ptype}: expected SPHERE = 0, CAPSULE = 1 or BOX = 2")


def link_mass_properties(hand: HandArrays, link: int, density: float, min_mass: float = 1e-3):
    """Mass [kg], centre of mass [m] (link frame), principal moments [kg m²] and principal-axes quaternion of one
    link from its collision primitives. A link without primitives gets ``min_mass`` as a 1 cm sphere."""
    prims = np.nonzero(hand.prim_link == link)[0]
    masses, coms, inertias = [], [], []
    for c in prims:
        m, I = _primitive_mass_inertia(int(hand.prim_type[c]), hand.prim_size[c], density)
        R = quat_to_matrix(hand.prim_X_link[c, 3:])
        masses.append(m)
        coms.append(hand.prim_X_link[c, :3])
        inertias.append(R @ I @ R.T)
    if not masses:
        r = 0.01
        return min_mass, np.zeros(3), np.full(3, 0.4 * min_mass * r * r), np.array([0.0, 0.0, 0.0, 1.0])
    total = float(np.sum(masses))
    com = np.sum([m * c for m, c in zip(masses, coms)], axis=0) / total
    I = np.zeros((3, 3))
    for m, c, Ic in zip(masses, coms, inertias):
        d = c - com
        I += Ic + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    if total < min_mass:
        I *= min_mass / total
        total = min_mass
    moments, axes = np.linalg.eigh(0.5 * (I + I.T))
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    return total, com, np.maximum(moments, 1e-12), matrix_to_quat(axes)


# ----------------------------------------------------------------------------------------------------------------
# USD writing.

@dataclass(frozen=True)
class HandUsdOptions:
    """Physical parameters authored into a hand stage."""

    density: float = 1000.0
    """Link density [kg/m³] for the mass properties computed from the collision primitives."""
    drive_stiffness: float = 5.0
    """Position-drive stiffness [N·m/rad] (authored per degree in USD)."""
    drive_damping: float = 0.1
    """Position-drive damping [N·m·s/rad] (authored per degree in USD)."""
    drive_max_force: float = 10.0
    """Drive torque limit [N·m]."""
    armature: float = 1e-3
    """Joint armature [kg m²] (``newton:armature``), stabilises stiff PD drives on light links."""


def _f(x) -> float:
    """Shortest decimal of a value's float32 rounding (the hand arrays are float32; keeps the .usda readable)."""
    return float(str(np.float32(x))) if abs(float(x)) > 1e-30 else 0.0


def _set_pose(xformable: UsdGeom.Xformable, p: np.ndarray, q: np.ndarray) -> None:
    xformable.ClearXformOpOrder()
    xformable.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*map(_f, p)))
    xformable.AddOrientOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Quatd(_f(q[3]), _f(q[0]), _f(q[1]), _f(q[2])))


def _gf_quatf(q: np.ndarray) -> Gf.Quatf:
    return Gf.Quatf(float(q[3]), float(q[0]), float(q[1]), float(q[2]))


def _new_stage(path: str | Path | None) -> Usd.Stage:
    if path is None:
        stage = Usd.Stage.CreateInMemory()
    else:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        layer = Sdf.Layer.FindOrOpen(str(path))
        if layer is not None:
            layer.Clear()
            stage = Usd.Stage.Open(layer)
        else:
            stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdPhysics.SetStageKilogramsPerUnit(stage, 1.0)
    return stage


def _check_identifier(name: str, what: str) -> None:
    if not Sdf.Path.IsValidIdentifier(name):
        raise HandSpecError(f"{what} {name!r} is not a valid USD prim name; use letters, digits and '_' only")


def write_hand_usd(hand: HandArrays, path: str | Path | None = None, *,
                   options: HandUsdOptions | None = None) -> Usd.Stage:
    """Author ``hand`` as a UsdPhysics articulation; save to ``path`` when given, return the stage.

    Layout: ``/<name>`` (default prim, ArticulationRootAPI) → ``links/<link>`` (rigid bodies at the rest pose,
    root at the origin) → ``<link>/collision_<k>`` (capsule / cube / sphere colliders) and ``joints/<joint>``. The
    root link has no joint to the world: choose fixed or floating base at load time
    (``ModelBuilder.add_usd(..., floating=False)``).
    """
    hand.validate()
    options = options or HandUsdOptions()
    _check_identifier(hand.name, "hand name")
    for n in hand.link_names:
        _check_identifier(n, "link name")
    stage = _new_stage(path)
    root = UsdGeom.Xform.Define(stage, f"/{hand.name}")
    stage.SetDefaultPrim(root.GetPrim())
    UsdPhysics.ArticulationRootAPI.Apply(root.GetPrim())
    root.GetPrim().SetCustomDataByKey("adfg:generator", "adfg_warp.usd.convert.write_hand_usd")
    UsdGeom.Scope.Define(stage, f"/{hand.name}/links")
    UsdGeom.Scope.Define(stage, f"/{hand.name}/joints")
    poses = hand_link_poses(hand)
    poses[:, :3] -= poses[0, :3]  # root at the origin (it is already, for HandModel's link_X_parent[0] = identity)

    link_paths = []
    for l, lname in enumerate(hand.link_names):
        lpath = f"/{hand.name}/links/{lname}"
        link_paths.append(lpath)
        xf = UsdGeom.Xform.Define(stage, lpath)
        _set_pose(xf, poses[l, :3], poses[l, 3:])
        prim = xf.GetPrim()
        UsdPhysics.RigidBodyAPI.Apply(prim)
        mass, com, moments, axes = link_mass_properties(hand, l, options.density)
        mapi = UsdPhysics.MassAPI.Apply(prim)
        mapi.CreateMassAttr(float(mass))
        mapi.CreateCenterOfMassAttr(Gf.Vec3f(*map(float, com)))
        mapi.CreateDiagonalInertiaAttr(Gf.Vec3f(*map(float, moments)))
        mapi.CreatePrincipalAxesAttr(_gf_quatf(axes))
        for k, c in enumerate(np.nonzero(hand.prim_link == l)[0]):
            cpath = f"{lpath}/collision_{k}"
            ptype, size = int(hand.prim_type[c]), hand.prim_size[c]
            if ptype == PRIM_SPHERE:
                geom = UsdGeom.Sphere.Define(stage, cpath)
                geom.CreateRadiusAttr(_f(size[0]))
                _set_pose(geom, hand.prim_X_link[c, :3], hand.prim_X_link[c, 3:])
            elif ptype == PRIM_CAPSULE:
                geom = UsdGeom.Capsule.Define(stage, cpath)
                geom.CreateAxisAttr(UsdGeom.Tokens.z)
                geom.CreateRadiusAttr(_f(size[0]))
                geom.CreateHeightAttr(_f(2.0 * size[1]))
                _set_pose(geom, hand.prim_X_link[c, :3], hand.prim_X_link[c, 3:])
            elif ptype == PRIM_BOX:
                geom = UsdGeom.Cube.Define(stage, cpath)
                geom.CreateSizeAttr(2.0)
                _set_pose(geom, hand.prim_X_link[c, :3], hand.prim_X_link[c, 3:])
                geom.AddScaleOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*map(_f, size)))
            else:
                raise HandSpecError(f"hand {hand.name!r}: prim_type[{c}] = {ptype}; expected 0, 1 or 2")
            UsdPhysics.CollisionAPI.Apply(geom.GetPrim())
            geom.GetPrim().CreateAttribute("adfg:primIndex", Sdf.ValueTypeNames.Int).Set(int(c))

    joint_paths: dict[int, str] = {}
    order = [l for l in range(1, hand.link_count) if not hand.is_mimic(l)]
    order += [l for l in range(1, hand.link_count) if hand.is_mimic(l)]  # leaders first: followers reference them
    for l in order:
        parent = int(hand.link_parent[l])
        jname = hand.joint_names[l] or f"joint_{hand.link_names[l]}"
        _check_identifier(jname, "joint name")
        jpath = f"/{hand.name}/joints/{jname}"
        jtype = int(hand.link_joint_type[l])
        X = hand.link_X_parent[l]
        if jtype == JOINT_FIXED:
            joint = UsdPhysics.FixedJoint.Define(stage, jpath)
            rot0, rot1 = X[3:], np.array([0.0, 0.0, 0.0, 1.0])
        else:
            axis = hand.link_joint_axis[l]
            align = quat_between(np.array([1.0, 0.0, 0.0]), axis)  # joint frame whose x is the axis
            rot0, rot1 = quat_mul(X[3:], align), align
            joint = UsdPhysics.RevoluteJoint.Define(stage, jpath)
            joint.CreateAxisAttr(UsdPhysics.Tokens.x)
            dof = int(hand.link_dof[l])
            s, o = float(hand.link_mimic_scale[l]), float(hand.link_mimic_offset[l])
            lo, hi = s * hand.joint_lower[dof] + o, s * hand.joint_upper[dof] + o
            lo, hi = min(lo, hi), max(lo, hi)
            joint.CreateLowerLimitAttr(float(lo * _DEG))
            joint.CreateUpperLimitAttr(float(hi * _DEG))
            jprim = joint.GetPrim()
            jprim.CreateAttribute("newton:armature", Sdf.ValueTypeNames.Float).Set(float(options.armature))
            if hand.is_mimic(l):
                leader = joint_paths[hand.dof_owner(dof)]
                jprim.AddAppliedSchema("NewtonMimicAPI")
                jprim.CreateRelationship("newton:mimicJoint").SetTargets([Sdf.Path(leader)])
                jprim.CreateAttribute("newton:mimicCoef0", Sdf.ValueTypeNames.Float).Set(float(o * _DEG))
                jprim.CreateAttribute("newton:mimicCoef1", Sdf.ValueTypeNames.Float).Set(s)
            else:
                drive = UsdPhysics.DriveAPI.Apply(jprim, "angular")
                drive.CreateTypeAttr("force")
                drive.CreateStiffnessAttr(float(options.drive_stiffness / _DEG))
                drive.CreateDampingAttr(float(options.drive_damping / _DEG))
                drive.CreateMaxForceAttr(float(options.drive_max_force))
                drive.CreateTargetPositionAttr(0.0)
                jprim.SetCustomDataByKey("adfg:dof", dof)
        joint.CreateBody0Rel().SetTargets([Sdf.Path(link_paths[parent])])
        joint.CreateBody1Rel().SetTargets([Sdf.Path(link_paths[l])])
        joint.CreateLocalPos0Attr(Gf.Vec3f(*map(float, X[:3])))
        joint.CreateLocalRot0Attr(_gf_quatf(rot0))
        joint.CreateLocalPos1Attr(Gf.Vec3f(0.0, 0.0, 0.0))
        joint.CreateLocalRot1Attr(_gf_quatf(rot1))
        joint_paths[l] = jpath
    if path is not None:
        stage.GetRootLayer().Save()
    return stage


@dataclass(frozen=True)
class ObjectMassProperties:
    """Mass properties of an object body in its canonical frame."""

    mass: float
    com: np.ndarray
    """Centre of mass [m], shape [3]."""
    moments: np.ndarray
    """Principal moments of inertia [kg m²], shape [3]."""
    axes: np.ndarray
    """Principal axes as a quaternion (x, y, z, w)."""


def object_mass_properties(vertices: np.ndarray, faces: np.ndarray, mass: float = 1.0) -> ObjectMassProperties:
    """Uniform-density mass properties of a closed mesh scaled to ``mass`` [kg] (divergence theorem). When the
    mesh is not closed (signed volume ≤ 0 or tiny), the solid box of its bounds is used instead."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))  # 6 × signed tetra volume
    volume = det.sum() / 6.0
    lo, hi = v.min(axis=0), v.max(axis=0)
    box_volume = float(np.prod(np.maximum(hi - lo, 1e-9)))
    if volume <= 1e-3 * box_volume:
        ext = hi - lo
        I = np.diag([ext[1] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[1] ** 2]) * mass / 12.0
        return ObjectMassProperties(mass, 0.5 * (lo + hi), np.diag(I).copy(), np.array([0.0, 0.0, 0.0, 1.0]))
    com = ((a + b + c) * det[:, None]).sum(axis=0) / (24.0 * volume)
    # Second moments ∫ x_i x_j dV over the tetrahedra (origin, a, b, c).
    S = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            S[i, j] = np.sum(det * (2 * (a[:, i] * a[:, j] + b[:, i] * b[:, j] + c[:, i] * c[:, j])
                                    + a[:, i] * b[:, j] + a[:, j] * b[:, i] + a[:, i] * c[:, j]
                                    + a[:, j] * c[:, i] + b[:, i] * c[:, j] + b[:, j] * c[:, i])) / 120.0
    density = mass / volume
    S = S * density - mass * np.outer(com, com)  # central second moments
    I = np.trace(S) * np.eye(3) - S
    moments, axes = np.linalg.eigh(0.5 * (I + I.T))
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    return ObjectMassProperties(mass, com, np.maximum(moments, 1e-12), matrix_to_quat(axes))


def object_prim_name(name: str) -> str:
    """A valid USD prim name for an object id (non-identifier characters → ``_``)."""
    out = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name)
    return out if out and not out[0].isdigit() else f"obj_{out}"


def write_object_usd(asset, path: str | Path | None = None, *, mass: float = 1.0, collider=None) -> Usd.Stage:
    """Author an :class:`~adfg_warp.objects.asset.ObjectAsset` as one free rigid body; return the stage.

    Layout: ``/<object>`` (default prim, RigidBodyAPI + MassAPI with ``mass`` [kg] and the uniform-density inertia,
    at the canonical frame) → ``collision`` (UsdGeom.Mesh, CollisionAPI + MeshCollisionAPI with approximation
    ``none`` so the triangle mesh itself collides; per-face ``adfg:faceLabel``). ``collider`` (optional, an asset in
    the same frame, e.g. a decimated copy) replaces the collision mesh; the mass properties stay ``asset``'s.
    """
    vertices = np.asarray(asset.vertices, dtype=np.float64)
    faces = np.asarray(asset.faces, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 4:
        raise AssetError(f"object {asset.name!r}: vertices has shape {vertices.shape}; expected [N ≥ 4, 3]")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) < 4:
        raise AssetError(f"object {asset.name!r}: faces has shape {faces.shape}; expected [F ≥ 4, 3]")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise AssetError(f"object {asset.name!r}: faces index vertices outside 0..{len(vertices) - 1}")
    if not np.all(np.isfinite(vertices)):
        raise AssetError(f"object {asset.name!r}: vertices contain NaN or inf; repair the mesh")
    if mass <= 0:
        raise AssetError(f"object {asset.name!r}: mass {mass} must be > 0 kg")
    stage = _new_stage(path)
    body = UsdGeom.Xform.Define(stage, f"/{object_prim_name(asset.name)}")
    stage.SetDefaultPrim(body.GetPrim())
    prim = body.GetPrim()
    prim.SetCustomDataByKey("adfg:objectName", asset.name)
    prim.SetCustomDataByKey("adfg:category", asset.category)
    UsdPhysics.RigidBodyAPI.Apply(prim)
    props = object_mass_properties(vertices, faces, mass)
    if collider is not None:
        asset = collider
        vertices = np.asarray(collider.vertices, dtype=np.float64)
        faces = np.asarray(collider.faces, dtype=np.int64)
    mapi = UsdPhysics.MassAPI.Apply(prim)
    mapi.CreateMassAttr(float(props.mass))
    mapi.CreateCenterOfMassAttr(Gf.Vec3f(*map(float, props.com)))
    mapi.CreateDiagonalInertiaAttr(Gf.Vec3f(*map(float, props.moments)))
    mapi.CreatePrincipalAxesAttr(_gf_quatf(props.axes))
    mesh = UsdGeom.Mesh.Define(stage, f"/{object_prim_name(asset.name)}/collision")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(vertices.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, dtype=np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(faces.reshape(-1).astype(np.int32)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    UsdPhysics.CollisionAPI.Apply(mesh.GetPrim())
    UsdPhysics.MeshCollisionAPI.Apply(mesh.GetPrim()).CreateApproximationAttr(UsdPhysics.Tokens.none)
    if asset.face_labels is not None:
        labels = np.asarray(asset.face_labels, dtype=np.int32)
        if labels.shape != (len(faces),):
            raise AssetError(f"object {asset.name!r}: face_labels has shape {labels.shape}; expected [{len(faces)}]")
        mesh.GetPrim().CreateAttribute("adfg:faceLabel", Sdf.ValueTypeNames.IntArray).Set(
            Vt.IntArray.FromNumpy(labels))
    if path is not None:
        stage.GetRootLayer().Save()
    return stage


# ----------------------------------------------------------------------------------------------------------------
# From the project's hand spec.

def hand_arrays_from_spec(spec) -> HandArrays:
    """:class:`HandArrays` of a :class:`~adfg_warp.hands.spec.HandSpec`, through the same host arrays that
    ``HandModel.from_spec`` puts on the device (so the USD, the FK kernel and the validator agree)."""
    from adfg_warp.hands.model import build_host_arrays

    host = build_host_arrays(spec, point_count=1)
    names = spec.link_names
    joint_names = [""] * len(names)
    for l, link in enumerate(names[1:], start=1):
        joint = spec.parent_joint(link)
        joint_names[l] = joint.name if joint is not None else ""
    flex = host.get("dof_flex_sign", np.zeros(spec.dof_count))
    return HandArrays(
        name=spec.name, link_names=tuple(names), joint_names=tuple(joint_names), dof_names=tuple(spec.dof_names),
        link_parent=host["link_parent"].astype(np.int32), link_X_parent=host["link_X_parent"].astype(np.float64),
        link_joint_axis=host["link_joint_axis"].astype(np.float64),
        link_joint_type=host["link_joint_type"].astype(np.int32), link_dof=host["link_dof"].astype(np.int32),
        link_mimic_scale=host["link_mimic_scale"].astype(np.float64),
        link_mimic_offset=host["link_mimic_offset"].astype(np.float64),
        joint_lower=host["joint_lower"].astype(np.float64), joint_upper=host["joint_upper"].astype(np.float64),
        prim_link=host["prim_link"].astype(np.int32), prim_type=host["prim_type"].astype(np.int32),
        prim_X_link=host["prim_X_link"].astype(np.float64).reshape(-1, 7),
        prim_size=host["prim_size"].astype(np.float64).reshape(-1, 3),
        flexion_dof=np.asarray(flex, dtype=np.float64),
    )


def hand_to_usd(spec, path: str | Path | None = None, *, options: HandUsdOptions | None = None) -> Usd.Stage:
    """Write the USD articulation of a hand spec (see :func:`write_hand_usd`)."""
    return write_hand_usd(hand_arrays_from_spec(spec), path, options=options)
