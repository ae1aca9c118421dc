"""Sanity of the six-axis test on hand-made Allegro grasps of a box (CPU, few worlds, short phases)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from validation_cases import BOX_CENTER, ENCLOSE, OPEN, PINCH
from validation_cases import box as _box

from adfg_warp.errors import ConfigError, SimulationError
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.validation.six_axis import SixAxisConfig, object_pose_in_wrist, validate_grasps

# The hand-made ENCLOSE starts off the box: its closing moves the box 3.3 cm, over the default settle bound (1 cm);
# these tests are about the six force phases, tests/validation/test_settle_bound.py about the bound. Their grasps
# are made for the uniform +0.5 rad closing (under the contact squeeze ENCLOSE's index presses 0 N), so they name it.
CFG = SixAxisConfig(settle_time=0.2, phase_time=0.2, dt=0.002, max_settle_displacement=0.05, squeeze="uniform")


@pytest.fixture(scope="module")
def spec():
    return load_hand_spec("allegro")


@pytest.fixture(scope="module")
def batch(spec):
    assets = [_box("far"), _box("near")]
    q = np.stack([ENCLOSE, OPEN, PINCH, ENCLOSE])
    obj = np.array([0, 0, 0, 1])
    return validate_grasps(spec, assets, q, obj, CFG, "cpu")


def test_pose_inverse():
    p, quat = object_pose_in_wrist(ENCLOSE)
    np.testing.assert_allclose(p, BOX_CENTER, atol=1e-7)
    np.testing.assert_allclose(quat, [0, 0, 0, 1], atol=1e-7)


def test_enclosing_grasp_holds(batch):
    assert batch.success[0], (batch.displacement[0], batch.rotation[0])
    assert batch.failed_phase[0] == -1
    assert np.all(batch.displacement[0] < CFG.max_displacement)
    assert np.all(np.isfinite(batch.displacement[0]))


def test_open_hand_fails_first_phase(batch):
    assert not batch.success[1]
    assert batch.failed_phase[1] == 0
    # 10 N on 1 kg for 0.2 s moves a free object ~0.2 m
    assert batch.displacement[1, 0] > 0.1


def test_one_sided_pinch_fails(batch):
    assert not batch.success[2]
    assert batch.failed_phase[2] >= 0


def test_functional_force(batch):
    """The index tip presses the far face: functional force when that face is functional, none when the
    functional part is the palm side; SR_func follows."""
    assert batch.func_force[0] > CFG.func_force_threshold
    assert batch.func_success[0]
    assert batch.success[3] and batch.func_force[3] < 1e-6 and not batch.func_success[3]


def test_same_seed_same_result_and_batch_independence(spec, batch):
    """Same inputs → identical results; a grasp's result does not depend on its batch companions or order."""
    assets = [_box("far"), _box("near")]
    again = validate_grasps(spec, assets, np.stack([PINCH, ENCLOSE]), np.array([0, 0]), CFG, "cpu")
    np.testing.assert_array_equal(again.displacement[1], batch.displacement[0])
    np.testing.assert_array_equal(again.rotation[1], batch.rotation[0])
    np.testing.assert_array_equal(again.displacement[0], batch.displacement[2])
    assert again.func_force[1] == batch.func_force[0]


def test_bad_input_raises(spec):
    with pytest.raises(SimulationError, match="needs"):
        validate_grasps(spec, [_box("far")], np.zeros((2, 5)), np.zeros(2, int), CFG, "cpu")
    with pytest.raises(SimulationError, match="outside"):
        validate_grasps(spec, [_box("far")], np.stack([ENCLOSE]), np.array([3]), CFG, "cpu")
    with pytest.raises(ConfigError, match="unknown"):
        SixAxisConfig.from_dict({"phase_tme": 1.0})
    with pytest.raises(ConfigError, match="force_frame"):
        SixAxisConfig.from_dict({"force_frame": "hand"})
    with pytest.raises(ConfigError, match="true or false"):
        SixAxisConfig.from_dict({"cuda_graph": "yes"})
    from adfg_warp.validation.colliders import COLLIDERS

    with pytest.raises(ConfigError, match=r"six_axis\.collider = 'voxels': allowed values are .*mesh") as err:
        SixAxisConfig.from_dict({"collider": "voxels"})
    assert all(name in str(err.value) for name in COLLIDERS)
    assert SixAxisConfig.from_dict({"collider": "mesh"}).collider == SixAxisConfig().collider == "mesh"


def _sphere_asset() -> ObjectAsset:
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=0.04)  # 5,120 faces
    labels = np.where(mesh.triangles_center[:, 0] > 0.02, PartLabel.FUNCTIONAL, PartLabel.GRASP).astype(np.int8)
    return ObjectAsset("ball", "test", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)


def test_collision_asset_decimates_and_keeps_labels_and_mass():
    from adfg_warp.usd.convert import object_mass_properties, write_object_usd
    from adfg_warp.validation.six_axis import collision_asset

    ball = _sphere_asset()
    assert collision_asset(ball, 0) is None and collision_asset(ball, 10_000) is None
    small = collision_asset(ball, 500)
    assert 0 < len(small.faces) <= 500
    # Every decimated vertex stays near the sphere; labels follow the side they came from.
    np.testing.assert_allclose(np.linalg.norm(small.vertices, axis=1), 0.04, atol=0.002)
    centres = small.vertices[small.faces].mean(axis=1)
    func = small.face_labels == PartLabel.FUNCTIONAL
    assert func.any() and np.all(centres[func, 0] > 0.015) and np.all(centres[~func, 0] < 0.025)
    # The USD body takes its collider from the decimated copy and its mass properties from the full mesh.
    from pxr import UsdGeom, UsdPhysics

    stage = write_object_usd(ball, mass=1.0, collider=small)
    body = stage.GetDefaultPrim()
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(body.GetPath().AppendChild("collision")))
    assert len(mesh.GetFaceVertexCountsAttr().Get()) == len(small.faces)
    com = np.array(UsdPhysics.MassAPI(body).GetCenterOfMassAttr().Get())
    np.testing.assert_allclose(com, object_mass_properties(ball.vertices, ball.faces, 1.0).com, atol=1e-6)


def test_contact_probe_reports_the_collision_load(spec):
    from adfg_warp.validation.six_axis import contact_probe

    full = contact_probe(spec, _box("far"), np.stack([ENCLOSE, ENCLOSE]), CFG, "cpu", steps=1)
    assert full["worlds"] == 2 and full["collider_faces"] == len(_box("far").faces) and full["collider"] == "mesh"
    assert full["triangle_pairs"] > 0 and full["contacts"] > 0 and full["collide_ms"] > 0 and full["solve_ms"] > 0
    assert full["triangle_pairs"] <= full["max_triangle_pairs"]


def test_worlds_with_different_objects_match_separate_simulations(spec):
    """One simulation may hold different objects (per-world meshes and mass properties); each world's result is
    the one it gets in a simulation of its object alone."""
    wide = _box("far")
    mesh = trimesh.creation.box(extents=(0.04, 0.08, 0.06)).subdivide()
    labels = np.where(mesh.triangles_center[:, 0] > 0.019, PartLabel.FUNCTIONAL, PartLabel.GRASP).astype(np.int8)
    narrow = ObjectAsset("box_small", "test", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)
    q = np.stack([ENCLOSE, ENCLOSE, PINCH])
    obj = np.array([1, 0, 1])
    mixed = validate_grasps(spec, [wide, narrow], q, obj, CFG, "cpu")
    alone_wide = validate_grasps(spec, [wide], q[1:2], np.array([0]), CFG, "cpu")
    alone_narrow = validate_grasps(spec, [narrow], q[[0, 2]], np.array([0, 0]), CFG, "cpu")
    np.testing.assert_array_equal(mixed.displacement[1], alone_wide.displacement[0])
    np.testing.assert_array_equal(mixed.displacement[[0, 2]], alone_narrow.displacement)
    np.testing.assert_array_equal(mixed.rotation[[0, 2]], alone_narrow.rotation)
    np.testing.assert_array_equal(mixed.func_force[[0, 2]], alone_narrow.func_force)
    assert mixed.func_force[1] == alone_wide.func_force[0]
    # the two objects really behave differently under the same grasp
    assert not np.array_equal(mixed.displacement[0], mixed.displacement[1])


def test_batch_size_respects_the_deterministic_triangle_budget():
    from dataclasses import replace

    from adfg_warp.validation.six_axis import DETERMINISTIC_TRIANGLE_PAIRS

    cfg = SixAxisConfig(worlds_per_batch=64, triangle_pairs_per_world=16384)
    assert cfg.batch_size("cpu") == DETERMINISTIC_TRIANGLE_PAIRS // 16384 == 63
    assert cfg.triangle_pairs(63) == 63 * 16384 <= DETERMINISTIC_TRIANGLE_PAIRS
    assert cfg.triangle_pairs(1000) == DETERMINISTIC_TRIANGLE_PAIRS
    free = replace(cfg, deterministic=False)
    assert free.batch_size("cpu") == 64 and free.triangle_pairs(64) == 64 * 16384
    assert SixAxisConfig(worlds_per_batch=8, triangle_pairs_per_world=1024).batch_size("cpu") == 8


def test_contact_overflow_is_reported(spec):
    """A triangle-pair budget far below what the grasp stages flags the batch; the default budget does not."""
    from dataclasses import replace

    q, obj = np.stack([ENCLOSE, ENCLOSE]), np.zeros(2, int)
    tight = validate_grasps(spec, [_box("far")], q, obj, replace(CFG, triangle_pairs_per_world=4), "cpu")
    assert tight.contact_overflow.all()
    roomy = validate_grasps(spec, [_box("far")], q, obj, CFG, "cpu")
    assert not roomy.contact_overflow.any()


def test_non_deterministic_contacts_run_and_agree_on_clear_cases(spec):
    """``deterministic: false`` (no triangle-pair cap, for large GPU batches) runs the same test: the enclosing grasp
    holds and the open hand fails, as with deterministic contacts."""
    from dataclasses import replace

    out = validate_grasps(spec, [_box("far")], np.stack([ENCLOSE, OPEN]), np.zeros(2, int),
                          replace(CFG, deterministic=False), "cpu")
    assert out.success.tolist() == [True, False]


def test_failed_graph_capture_falls_back_to_eager_steps(spec, batch, monkeypatch):
    """If CUDA graph capture of the Newton step fails, the test warns once and steps eagerly with the same results
    (forced here on the CPU: the simulation is told to use a graph and the capture raises)."""
    import adfg_warp.validation.simulation as simulation

    class FailingCapture:
        def __init__(self, *args, **kwargs):
            pass

        def __enter__(self):
            raise RuntimeError("operation not permitted when stream is capturing")

        def __exit__(self, *exc):
            return False

    init = simulation.Simulation.__init__

    def init_with_graph(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.use_graph = True

    monkeypatch.setattr(simulation.wp, "ScopedCapture", FailingCapture)
    monkeypatch.setattr(simulation.Simulation, "__init__", init_with_graph)
    q = np.stack([ENCLOSE, OPEN, PINCH, ENCLOSE])
    with pytest.warns(RuntimeWarning, match="graph capture of the Newton step failed") as caught:
        out = validate_grasps(spec, [_box("far"), _box("near")], q, np.array([0, 0, 0, 1]), CFG, "cpu")
    assert len([w for w in caught if "graph capture" in str(w.message)]) == 1  # one simulation, one warning
    np.testing.assert_array_equal(out.displacement, batch.displacement)
    np.testing.assert_array_equal(out.success, batch.success)


def test_on_batch_reports_each_simulation_with_final_rows(spec, batch):
    """``on_batch(indices, result)`` runs once per simulation, and the rows it reports are already final (the CLI
    stores them batch by batch); ``progress(grasps, phase)`` runs before each simulation's build and after every
    step, its shares adding up to the grasps."""
    import itertools
    from dataclasses import replace

    from adfg_warp.validation.six_axis import AXIS_NAMES

    q = np.stack([ENCLOSE, OPEN, PINCH, ENCLOSE])
    seen, calls = [], []
    out = validate_grasps(spec, [_box("far"), _box("near")], q, np.array([0, 0, 0, 1]),
                          replace(CFG, worlds_per_batch=2), "cpu",
                          on_batch=lambda idx, result: seen.append((idx.copy(), result.take(idx), len(calls))),
                          progress=lambda grasps, phase: calls.append((grasps, phase)))
    assert CFG.test_steps == CFG.settle_steps + 6 * CFG.phase_steps == 700
    one = [("build", 1), ("settle", CFG.settle_steps)] + [(name, CFG.phase_steps) for name in AXIS_NAMES]
    runs = [(phase, len(list(group))) for phase, group in itertools.groupby(phase for _, phase in calls)]
    assert runs == one + one  # two simulations: a build call, then one call per step of each phase
    shares = np.array([grasps for grasps, phase in calls if phase != "build"])
    assert np.all([grasps == 0.0 for grasps, phase in calls if phase == "build"])
    np.testing.assert_allclose(shares, 2 / CFG.test_steps)  # two worlds each
    np.testing.assert_allclose(shares.sum(), len(q))
    assert [n for _, _, n in seen] == [1 + CFG.test_steps, 2 + 2 * CFG.test_steps]  # progress comes before on_batch
    seen = [(idx, part) for idx, part, _ in seen]
    assert len(seen) == 2
    assert sorted(np.concatenate([idx for idx, _ in seen]).tolist()) == [0, 1, 2, 3]
    for idx, part in seen:
        np.testing.assert_array_equal(part.displacement, out.displacement[idx])
        np.testing.assert_array_equal(part.func_success, out.func_success[idx])
    np.testing.assert_array_equal(out.displacement, batch.displacement)
    np.testing.assert_array_equal(out.func_success, batch.func_success)
