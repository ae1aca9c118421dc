"""The six-axis test with ``collider: sdf`` on the hand-made Allegro grasps of a box (as test_six_axis.py): the
enclosing grasp holds, an open hand and a one-sided pinch fail, the functional force is read from the sdf contacts,
results do not depend on the batch, and a ball dropped into the notched block's slot rests on the slot floor (the
concave object is not hulled)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh

from adfg_warp.errors import ConfigError
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.usd.convert import hand_arrays_from_spec
from adfg_warp.validation.colliders import solver_capacity
from adfg_warp.validation.config import SixAxisConfig
from adfg_warp.validation.sdf_collider import ROWS_PER_SHAPE, SdfCollider, contact_rows
from adfg_warp.validation.simulation import Simulation
from adfg_warp.validation.six_axis import validate_grasps
from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

# max_settle_*: the hand-made ENCLOSE starts off the box; its closing moves and turns it (issue 15 bound: 1 cm, 10°)
# squeeze: the uniform closing ENCLOSE is made for, as in test_six_axis.py (its twin for the mesh collider).
CFG = SixAxisConfig(settle_time=0.2, phase_time=0.2, dt=0.002, collider="sdf", max_settle_displacement=0.05,
                    max_settle_rotation_deg=30.0, squeeze="uniform")
BOX_CENTER = np.array([0.045, 0.0, 0.04])  # palm frame, as test_six_axis.py


def _box(func_side: str) -> ObjectAsset:
    mesh = trimesh.creation.box(extents=(0.05, 0.1, 0.05)).subdivide().subdivide()
    c = mesh.triangles_center
    func = c[:, 0] > 0.024 if func_side == "far" else c[:, 0] < -0.024
    labels = np.where(func, PartLabel.FUNCTIONAL, PartLabel.GRASP).astype(np.int8)
    return ObjectAsset(f"box_{func_side}", "test", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)


def _grasp(joints) -> np.ndarray:
    return np.concatenate([-BOX_CENTER, [1, 0, 0, 0, 1, 0], joints]).astype(np.float32)


ENCLOSE = _grasp([0, 0.5, 0.5, 0.5] * 3 + [1.2, 0.3, 0.3, 0.3])
OPEN = _grasp([0, -0.19, -0.17, -0.2] * 3 + [0.27, -0.1, -0.18, -0.16])
PINCH = _grasp([0, 0.5, 0.5, 0.5] + [0, -0.19, -0.17, -0.2] * 2 + [0.27, -0.1, -0.18, -0.16])


@pytest.fixture(scope="module")
def spec():
    return load_hand_spec("allegro")


@pytest.fixture(scope="module")
def batch(spec):
    q = np.stack([ENCLOSE, OPEN, PINCH, ENCLOSE])
    return validate_grasps(spec, [_box("far"), _box("near")], q, np.array([0, 0, 0, 1]), CFG, "cpu")


def test_enclosing_grasp_holds(batch):
    assert batch.success[0], (batch.displacement[0], batch.rotation[0])
    assert np.all(batch.displacement[0] < CFG.max_displacement)
    assert not batch.contact_overflow.any()


def test_open_hand_fails_first_phase(batch):
    assert not batch.success[1] and batch.failed_phase[1] == 0
    assert batch.displacement[1, 0] > 0.1


def test_one_sided_pinch_fails(batch):
    assert not batch.success[2] and batch.failed_phase[2] >= 0


def test_functional_force_from_sdf_contacts(batch):
    """The index tip presses the far face: force when that face is functional, none when the palm side is."""
    assert batch.func_force[0] > CFG.func_force_threshold and batch.func_success[0]
    assert batch.success[3] and batch.func_force[3] < 1e-6 and not batch.func_success[3]


def test_batch_independence_is_bit_identical(spec, batch):
    """A grasp's result does not depend on its batch companions, their number or order: the same grasps in
    simulations of 2, 4 (the fixture) and 5 worlds."""
    two = validate_grasps(spec, [_box("far")], np.stack([PINCH, ENCLOSE]), np.array([0, 0]), CFG, "cpu")
    five = validate_grasps(spec, [_box("far")], np.stack([OPEN, ENCLOSE, PINCH, OPEN, ENCLOSE]), np.zeros(5, int),
                           CFG, "cpu")
    for key in ("displacement", "rotation", "func_force", "settle_displacement", "success", "func_success"):
        ref = getattr(batch, key)
        for got, enclose, pinch in ((getattr(two, key), 1, 0), (getattr(five, key), 4, 2)):
            np.testing.assert_array_equal(got[enclose], ref[0], err_msg=key)
            np.testing.assert_array_equal(got[pinch], ref[2], err_msg=key)
        np.testing.assert_array_equal(getattr(five, key)[[0, 3]], ref[[1, 1]], err_msg=key)


def test_too_few_solver_contacts_is_a_config_error(spec):
    """The sdf collider cannot overflow: every hand shape has fixed rows, and the solver must have room for them."""
    with pytest.raises(ConfigError, match="nconmax >= 210"):  # 21 Allegro shapes x at least 10 rows
        SdfCollider(replace(CFG, nconmax=64), _simulation(spec, CFG).model, 1)


def _simulation(spec, cfg: SixAxisConfig) -> Simulation:
    """A one-world simulation of ENCLOSE on the box (its model: the layout the sdf collider sees)."""
    hand = hand_arrays_from_spec(spec)
    return Simulation(hand, hand_stage(hand, cfg), [object_inputs(_box("far"), cfg)], np.zeros(1, np.int64),
                      functional_links(spec, hand), np.stack([ENCLOSE]), cfg, "cpu", None)


def test_the_simulation_makes_room_for_every_hand_shape(spec):
    """``six_axis.nconmax`` is a floor: a hand with more primitives than it holds (LEAP) gets ``ROWS_PER_SHAPE`` rows
    per shape and ``njmax`` in the same ratio, and a hand that fits keeps the configured values (its results)."""
    model = _simulation(spec, CFG).model
    need = contact_rows(model, 1)
    assert need == 21 * ROWS_PER_SHAPE  # Allegro: 21 shapes against the object
    assert solver_capacity(CFG, model, 1) == CFG  # 336 <= 400
    small = replace(CFG, nconmax=64, njmax=256)
    room = solver_capacity(small, model, 1)
    assert (room.nconmax, room.njmax) == (need, -(-256 * need // 64))
    assert solver_capacity(replace(small, collider="mesh"), model, 1) == replace(small, collider="mesh")
    sim = _simulation(spec, small)  # a validation at nconmax 64 runs (the collider alone refuses it, above)
    assert (sim.cfg.nconmax, sim.cfg.njmax) == (need, room.njmax)
    assert sim.collider.rows_per_world == need


def test_concave_object_collides_with_its_triangles():
    """As tests/usd's notched-block test, with the sdf collider and the six-axis solver settings: an 8 mm ball
    dropped into the slot rests on the slot floor (z = 5 mm + r), 1.5 cm inside the block's convex hull."""
    import newton
    import warp as wp

    from adfg_warp.usd.convert import write_object_usd
    from adfg_warp.validation.sdf_collider import SdfCollider

    block = trimesh.creation.box(extents=(0.06, 0.04, 0.04))
    slot = trimesh.creation.box(extents=(0.02, 0.06, 0.03))
    slot.apply_translation((0.0, 0.0, 0.02))
    mesh = block.difference(slot)
    asset = ObjectAsset("notched_block", "test", np.asarray(mesh.vertices), np.asarray(mesh.faces), None)
    t = newton.ModelBuilder(gravity=(0.0, 0.0, -9.81))
    newton.solvers.SolverMuJoCo.register_custom_attributes(t)
    t.default_shape_cfg.gap = 0.005
    ball = t.add_body(xform=wp.transform((0.0, 0.0, 0.016), wp.quat_identity()))
    t.add_shape_sphere(ball, radius=0.008)
    t.add_usd(write_object_usd(asset), floating=False, load_visual_shapes=False)
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, -9.81))
    builder.replicate(t, 1)
    model = builder.finalize("cpu")
    collider = SdfCollider(replace(CFG, nconmax=60), model, 1)
    solver = newton.solvers.SolverMuJoCo(model, use_mujoco_contacts=False, njmax=200, nconmax=60)
    s0, s1, control = model.state(), model.state(), model.control()
    for _ in range(150):
        collider.collide(s0)
        solver.step(s0, s1, control, collider.contacts, 0.002)
        s0, s1 = s1, s0
    z = float(s0.body_q.numpy()[ball, 2])
    assert abs(z - 0.013) < 0.002, z


def test_stop_decided_keeps_verdicts_and_skips_decided_phases(spec, batch):
    """``stop_decided``: the open hand and the pinch get the same verdicts, failed phases and per-phase pose change
    up to their failed phase; once both are decided the other phases are not run (stored as inf)."""
    got = validate_grasps(spec, [_box("far")], np.stack([OPEN, PINCH]), np.array([0, 0]),
                          replace(CFG, stop_decided=True), "cpu")
    for i, ref in ((0, 1), (1, 2)):
        assert got.success[i] == batch.success[ref] and got.failed_phase[i] == batch.failed_phase[ref]
        k = int(got.failed_phase[i])
        np.testing.assert_array_equal(got.displacement[i, :k + 1], batch.displacement[ref, :k + 1])
        np.testing.assert_array_equal(got.func_force[i], batch.func_force[ref])
    last = int(got.failed_phase.max())
    assert last < 5 and np.all(np.isinf(got.displacement[:, last + 1:]))


def test_solver_row_overflow_is_flagged(spec):
    """Constraint rows beyond ``njmax`` (MuJoCo Warp drops them) set ``contact_overflow`` for that grasp."""
    short = replace(CFG, settle_time=0.02, phase_time=0.002)
    full = validate_grasps(spec, [_box("far")], np.stack([ENCLOSE, OPEN]), np.zeros(2, int), short, "cpu")
    assert not full.contact_overflow.any()
    small = validate_grasps(spec, [_box("far")], np.stack([ENCLOSE, OPEN]), np.zeros(2, int),
                            replace(short, njmax=12), "cpu")
    assert small.contact_overflow.tolist() == [True, False]
