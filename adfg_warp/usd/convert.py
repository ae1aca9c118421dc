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

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adfg_warp.errors import AssetError, HandSpecError
from adfg_warp.kernels.enums import JointType, PrimType
from adfg_warp.rotations import quat_between, quat_mul
from adfg_warp.usd.hand_arrays import HandArrays, hand_arrays_from_spec, hand_link_poses
from adfg_warp.usd.mass import link_mass_properties, object_mass_properties

try:  # pxr is a hard dependency (usd-core); import lazily-failing so the message is clear
    from pxr import Gf, Sdf, Usd, UsdGeom, UsdPhysics, Vt
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError("adfg_warp.usd needs usd-core: pip install 'usd-core>=25.5'") from exc

__all__ = ["HandArrays", "HandUsdOptions", "hand_arrays_from_spec", "hand_to_usd", "object_mass_properties",
           "object_prim_name", "write_hand_usd", "write_object_usd"]  # HandArrays & co. re-exported for validation/

_DEG = 180.0 / np.pi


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
            if ptype == PrimType.SPHERE:
                geom = UsdGeom.Sphere.Define(stage, cpath)
                geom.CreateRadiusAttr(_f(size[0]))
                _set_pose(geom, hand.prim_X_link[c, :3], hand.prim_X_link[c, 3:])
            elif ptype == PrimType.CAPSULE:
                geom = UsdGeom.Capsule.Define(stage, cpath)
                geom.CreateAxisAttr(UsdGeom.Tokens.z)
                geom.CreateRadiusAttr(_f(size[0]))
                geom.CreateHeightAttr(_f(2.0 * size[1]))
                _set_pose(geom, hand.prim_X_link[c, :3], hand.prim_X_link[c, 3:])
            elif ptype == PrimType.BOX:
                geom = UsdGeom.Cube.Define(stage, cpath)
                geom.CreateSizeAttr(2.0)
                _set_pose(geom, hand.prim_X_link[c, :3], hand.prim_X_link[c, 3:])
                geom.AddScaleOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*map(_f, size)))
            else:
                raise HandSpecError(f"hand {hand.name!r}: prim_type[{c}] = {ptype} is not a PrimType code")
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
        if jtype == JointType.FIXED:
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


def hand_to_usd(spec, path: str | Path | None = None, *, options: HandUsdOptions | None = None) -> Usd.Stage:
    """Write the USD articulation of a hand spec (see :func:`write_hand_usd`)."""
    return write_hand_usd(hand_arrays_from_spec(spec), path, options=options)
