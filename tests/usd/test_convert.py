"""USD conversion: committed assets are current, hands and objects round-trip through Newton's ``add_usd``."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import convert_usd  # tools/ (pytest pythonpath)
import newton
import numpy as np
import pytest
import warp as wp
from adfg_warp.kernels.enums import PrimType
from pxr import Usd, UsdPhysics

from adfg_warp.hands import layout
from adfg_warp.hands.fk import link_transforms
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import load_hand_spec, spec_from_dict, spec_to_dict
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.usd.convert import HandUsdOptions, hand_to_usd, write_object_usd
from adfg_warp.usd.hand_arrays import hand_arrays_from_model, hand_arrays_from_spec, hand_link_poses
from adfg_warp.usd.mass import link_mass_properties, object_mass_properties
from adfg_warp.usd.newton_io import add_hand_usd, add_object_usd

REPO = Path(__file__).resolve().parents[2]
HANDS = ("shadow", "allegro")


def _project_fk(spec, dof_q: np.ndarray) -> np.ndarray:
    """Link transforms [G, L, 7] from the project's FK kernel, wrist at the identity."""
    model = HandModel.from_spec(spec, "cpu", point_count=1)
    G = dof_q.shape[0]
    q = layout.make_q(np.zeros((G, 3)), np.tile(np.eye(3), (G, 1, 1)), dof_q)  # wrist at the identity
    out = link_transforms(model, wp.array(q, dtype=float, device="cpu"))
    return out.numpy().reshape(G, model.link_count, 7)


def _quat_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a − b| up to the quaternion sign (≈ half the rotation angle between them for small angles)."""
    a, b = a.astype(np.float64), b.astype(np.float64)
    return np.minimum(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


def test_committed_usd_assets_are_current(tmp_path):
    for path in convert_usd.convert(list(HANDS), tmp_path):
        committed = REPO / "usd_assets" / path.name
        assert committed.is_file(), f"{committed} missing: run python tools/convert_usd.py"
        assert path.read_bytes() == committed.read_bytes(), f"{committed} is stale: run python tools/convert_usd.py"


def test_usd_writing_is_deterministic(tmp_path):
    spec = load_hand_spec("allegro")
    hand_to_usd(spec, tmp_path / "a.usda")
    hand_to_usd(spec, tmp_path / "b.usda")
    assert (tmp_path / "a.usda").read_bytes() == (tmp_path / "b.usda").read_bytes()


@pytest.mark.parametrize("hand_name", HANDS)
def test_hand_usd_schema(hand_name):
    spec = load_hand_spec(hand_name)
    stage = Usd.Stage.Open(str(REPO / "usd_assets" / f"{hand_name}.usda"))
    root = stage.GetDefaultPrim()
    assert root.HasAPI(UsdPhysics.ArticulationRootAPI)
    bodies = [p for p in stage.Traverse() if p.HasAPI(UsdPhysics.RigidBodyAPI)]
    assert len(bodies) == len(spec.links)
    assert all(p.HasAPI(UsdPhysics.MassAPI) for p in bodies)
    colliders = [p for p in stage.Traverse() if p.HasAPI(UsdPhysics.CollisionAPI)]
    assert len(colliders) == sum(len(link.collision) for link in spec.links)
    revolute = [p for p in stage.Traverse() if p.IsA(UsdPhysics.RevoluteJoint)]
    assert len(revolute) == sum(1 for j in spec.joints if j.type == "revolute")


@pytest.mark.parametrize("hand_name", HANDS)
def test_hand_roundtrip_fk_matches_project_fk(hand_name):
    """add_usd → Newton eval_fk at random joint angles equals the project's FK kernel to 1e-5 m."""
    spec = load_hand_spec(hand_name)
    hand = hand_arrays_from_spec(spec)
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
    index = add_hand_usd(builder, Usd.Stage.Open(str(REPO / "usd_assets" / f"{hand_name}.usda")), hand)
    model = builder.finalize("cpu")
    rng = np.random.default_rng(7)
    G = 3
    dof_q = rng.uniform(hand.joint_lower, hand.joint_upper, size=(G, hand.dof_count)).astype(np.float32)
    ours = _project_fk(spec, dof_q)
    for g in range(G):
        joint_q = model.joint_q.numpy()
        joint_q[index.dof_coord] = dof_q[g]
        state = model.state()
        newton.eval_fk(model, wp.array(joint_q, dtype=float, device="cpu"), model.joint_qd, state)
        body_q = state.body_q.numpy()[index.link_body]
        np.testing.assert_allclose(body_q[:, :3], ours[g, :, :3], atol=1e-5)
        assert np.max(_quat_distance(body_q[:, 3:], ours[g, :, 3:])) < 1e-5
        # host FK of the converter agrees too
        host = hand_link_poses(hand, dof_q[g])
        np.testing.assert_allclose(host[:, :3], ours[g, :, :3], atol=1e-5)


def test_limits_drives_armature_roundtrip():
    """USD stores degrees and per-degree gains; Newton must read back radians and per-radian gains."""
    spec = load_hand_spec("allegro")
    hand = hand_arrays_from_spec(spec)
    options = HandUsdOptions(drive_stiffness=3.0, drive_damping=0.25, armature=2e-3)
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
    index = add_hand_usd(builder, hand_to_usd(spec, options=options), hand)
    model = builder.finalize("cpu")
    np.testing.assert_allclose(model.joint_limit_lower.numpy()[index.dof_qd], hand.joint_lower, atol=1e-5)
    np.testing.assert_allclose(model.joint_limit_upper.numpy()[index.dof_qd], hand.joint_upper, atol=1e-5)
    np.testing.assert_allclose(model.joint_target_ke.numpy()[index.dof_qd], 3.0, rtol=1e-5)
    np.testing.assert_allclose(model.joint_target_kd.numpy()[index.dof_qd], 0.25, rtol=1e-5)
    np.testing.assert_allclose(model.joint_armature.numpy()[index.dof_qd], 2e-3, rtol=1e-5)
    # Link masses: density 1000 kg/m³ times the analytic volume of the link's primitives (1 g without primitives).
    volume = {PrimType.SPHERE: lambda s: 4 / 3 * np.pi * s[0] ** 3,
              PrimType.CAPSULE: lambda s: np.pi * s[0] ** 2 * 2 * s[1] + 4 / 3 * np.pi * s[0] ** 3,
              PrimType.BOX: lambda s: 8 * s[0] * s[1] * s[2]}
    expected = np.full(hand.link_count, 1e-3)
    for l in range(hand.link_count):
        prims = np.nonzero(hand.prim_link == l)[0]
        if len(prims):
            expected[l] = 1000.0 * sum(volume[PrimType(int(hand.prim_type[c]))](hand.prim_size[c]) for c in prims)
    np.testing.assert_allclose(model.body_mass.numpy()[index.link_body], expected, rtol=1e-6)


def test_hand_arrays_from_model_equal_from_spec():
    spec = load_hand_spec("shadow")
    a, b = hand_arrays_from_spec(spec), hand_arrays_from_model(HandModel.from_spec(spec, "cpu"))
    for f in fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert type(x) is type(y) and np.array_equal(x, y), f.name
    assert a.joint_names[0] == "" and a.joint_names[1:] == tuple(spec.parent_joint(n).name for n in a.link_names[1:])


@pytest.mark.parametrize("kind", ["sphere", "capsule", "box"])
def test_link_mass_properties_match_trimesh(kind):
    """Mass, centre of mass and inertia of a link with one posed primitive against trimesh's integration of the
    primitive's mesh."""
    import dataclasses

    import trimesh

    from adfg_warp.rotations import matrix_to_quat, quat_to_matrix

    size = {"sphere": np.array([0.012, 0.0, 0.0]), "capsule": np.array([0.01, 0.02, 0.0]),
            "box": np.array([0.02, 0.01, 0.005])}[kind]
    rot = quat_to_matrix([0.3, -0.2, 0.5, 0.8])
    pos = np.array([0.01, -0.03, 0.02])
    hand = dataclasses.replace(hand_arrays_from_spec(load_hand_spec("allegro")), prim_link=np.array([2], np.int32),
                               prim_type=np.array([PrimType[kind.upper()]], np.int32),
                               prim_X_link=np.concatenate([pos, matrix_to_quat(rot)])[None], prim_size=size[None])
    mesh = {"sphere": lambda: trimesh.creation.icosphere(subdivisions=6, radius=size[0]),
            "capsule": lambda: trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[64, 64]),
            "box": lambda: trimesh.creation.box(extents=2 * size)}[kind]()
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, pos
    mesh.apply_transform(pose)
    mesh.density = 1000.0
    mass, com, moments, axes = link_mass_properties(hand, 2, 1000.0)
    R = quat_to_matrix(axes)
    np.testing.assert_allclose(mass, mesh.mass, rtol=3e-3)  # polygonised: volume 0.2 % low
    np.testing.assert_allclose(com, mesh.center_mass, atol=1e-7)
    np.testing.assert_allclose(R @ np.diag(moments) @ R.T, mesh.moment_inertia, rtol=5e-3, atol=1e-3 * moments.max())
    assert link_mass_properties(hand, 1, 1000.0)[0] == 1e-3  # a link without primitives: the 1 g minimum


def test_mimic_joint_roundtrip():
    """A coupled joint becomes a Newton mimic constraint with the spec's scale and offset."""
    data = spec_to_dict(load_hand_spec("allegro"))
    joints = data["joints"]
    follower = next(j for j in joints if j["name"] == "ffj3")
    follower["mimic"] = {"joint": "ffj2", "scale": 0.8, "offset": 0.1}
    data["flexion"] = {k: v for k, v in data["flexion"].items() if k != "ffj3"}
    data["functional"] = {k: v for k, v in data.get("functional", {}).items()}
    spec = spec_from_dict(data, source="<test mimic>")
    hand = hand_arrays_from_spec(spec)
    assert "ffj3" not in hand.dof_names
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
    add_hand_usd(builder, hand_to_usd(spec), hand)
    model = builder.finalize("cpu")
    labels = list(model.joint_label)
    mimic = model.joint_mimic_joint.numpy()
    followers = np.nonzero(mimic >= 0)[0]
    assert len(followers) == 1
    assert labels[followers[0]].endswith("/ffj3") and labels[mimic[followers[0]]].endswith("/ffj2")
    np.testing.assert_allclose(model.joint_mimic_coeffs.numpy()[followers[0]], [0.1, 0.8], atol=1e-6)


def _notched_block() -> ObjectAsset:
    """A 6 × 4 × 4 cm block with a 2 cm wide, 3 cm deep slot cut from the top: concave (a U seen from the side)."""
    import trimesh

    block = trimesh.creation.box(extents=(0.06, 0.04, 0.04))
    slot = trimesh.creation.box(extents=(0.02, 0.06, 0.03))
    slot.apply_translation((0.0, 0.0, 0.02))
    mesh = block.difference(slot)
    assert mesh.is_watertight
    labels = np.where(mesh.triangles_center[:, 2] > 0.0, 2, 1).astype(np.int8)
    return ObjectAsset("notched_block", "test", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)


def test_object_usd_mass_labels_and_mesh_collider():
    asset = _notched_block()
    stage = write_object_usd(asset)
    prim = stage.GetDefaultPrim()
    assert prim.HasAPI(UsdPhysics.RigidBodyAPI) and prim.HasAPI(UsdPhysics.MassAPI)
    mesh = stage.GetPrimAtPath(prim.GetPath().AppendChild("collision"))
    assert mesh.HasAPI(UsdPhysics.MeshCollisionAPI)
    assert UsdPhysics.MeshCollisionAPI(mesh).GetApproximationAttr().Get() == "none"
    np.testing.assert_array_equal(np.array(mesh.GetAttribute("adfg:faceLabel").Get()), asset.face_labels)
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
    body, shapes = add_object_usd(builder, stage)
    model = builder.finalize("cpu")
    assert abs(float(model.body_mass.numpy()[body]) - 1.0) < 1e-6
    assert len(shapes) == 1
    assert int(model.shape_type.numpy()[shapes[0]]) == int(newton.GeoType.MESH)
    src = builder.shape_source[shapes[0]]
    unique = np.unique(np.round(np.asarray(src.vertices, dtype=np.float64), 6), axis=0)
    assert len(unique) == len(asset.vertices), "the collider must be the mesh itself"
    assert np.any(np.isclose(unique[:, 2], 0.005)), "the slot floor (inside the convex hull) must survive"
    assert len(src.indices) == 3 * len(asset.faces)


def test_object_mass_properties_match_trimesh():
    import trimesh

    mesh = trimesh.creation.box(extents=(0.1, 0.04, 0.02))
    mesh.apply_translation((0.01, -0.02, 0.005))
    props = object_mass_properties(mesh.vertices, mesh.faces, mass=1.0)
    mesh.density = 1.0 / mesh.volume
    np.testing.assert_allclose(props.com, mesh.center_mass, atol=1e-9)
    np.testing.assert_allclose(np.sort(props.moments), np.sort(np.linalg.eigvalsh(mesh.moment_inertia)), rtol=1e-6)


def test_concave_object_collides_with_its_triangles():
    """A 8 mm ball dropped into the slot of the notched block rests on the slot floor (z = 5 mm + r), inside the
    block's convex hull: the object collider is not hulled. Same solver path as the six-axis test."""
    asset = _notched_block()
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, -9.81))
    newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
    builder.default_shape_cfg.gap = 0.005
    builder.add_usd(write_object_usd(asset), floating=False, load_visual_shapes=False)
    ball = builder.add_body(xform=wp.transform((0.0, 0.0, 0.016), wp.quat_identity()))
    builder.add_shape_sphere(ball, radius=0.008)
    model = builder.finalize("cpu")
    solver = newton.solvers.SolverMuJoCo(model, use_mujoco_contacts=False, njmax=200, nconmax=60)
    pipeline = newton.CollisionPipeline(model, deterministic=True)
    contacts = pipeline.contacts()
    s0, s1, control = model.state(), model.state(), model.control()
    for _ in range(150):
        pipeline.collide(s0, contacts)
        solver.step(s0, s1, control, contacts, 0.002)
        s0, s1 = s1, s0
    z = float(s0.body_q.numpy()[ball, 2])
    assert abs(z - 0.013) < 0.002, z
