"""USD conversion: committed assets are current, hands and objects round-trip through Newton's ``add_usd``."""

from __future__ import annotations

import sys
from pathlib import Path

import newton
import numpy as np
import pytest
import warp as wp
from pxr import Usd, UsdPhysics

from adfg_warp.hands.fk import link_transforms
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import load_hand_spec, spec_from_dict, spec_to_dict
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.usd.convert import (
    HandUsdOptions,
    hand_arrays_from_spec,
    hand_link_poses,
    hand_to_usd,
    object_mass_properties,
    write_object_usd,
)
from adfg_warp.usd.newton_io import add_hand_usd, add_object_usd

REPO = Path(__file__).resolve().parents[2]
HANDS = ("shadow", "allegro")


def _project_fk(spec, dof_q: np.ndarray) -> np.ndarray:
    """Link transforms [G, L, 7] from the project's FK kernel, wrist at the identity."""
    model = HandModel.from_spec(spec, "cpu", point_count=1)
    G = dof_q.shape[0]
    q = np.zeros((G, 9 + spec.dof_count), dtype=np.float32)
    q[:, 3] = 1.0  # a = x axis
    q[:, 7] = 1.0  # b = y axis
    q[:, 9:] = dof_q
    out = link_transforms(model, wp.array(q, dtype=float, device="cpu"))
    return out.numpy().reshape(G, model.link_count, 7)


def _quat_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a − b| up to the quaternion sign (≈ half the rotation angle between them for small angles)."""
    a, b = a.astype(np.float64), b.astype(np.float64)
    return np.minimum(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


def test_committed_usd_assets_are_current(tmp_path):
    sys.path.insert(0, str(REPO / "tools"))
    try:
        import convert_usd
    finally:
        sys.path.pop(0)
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
    mass = model.body_mass.numpy()[index.link_body]
    assert np.all(mass > 0) and abs(mass.sum() - 0.6) < 0.5  # density 1000 on the primitives: a few hundred grams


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
