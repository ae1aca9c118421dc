"""The squeeze targets of the six-axis test (adfg_warp/validation/squeeze.py, issue 15): the force distribution
against a general QP solver, the contact search against the primitive-SDF reference, the Jacobian-transpose torques
against finite differences, the uniform mode against its formula, determinism, and the six-axis test driven by it."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.optimize import minimize
from validation_cases import ENCLOSE, OPEN, PINCH
from validation_cases import box as _box

from adfg_warp.energy import HandGeometry, primitive_sdf
from adfg_warp.errors import ConfigError, SimulationError
from adfg_warp.hands import layout
from adfg_warp.hands.fk import link_transforms
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.hands.torch_fk import TorchHandFK
from adfg_warp.usd.hand_arrays import hand_arrays_from_spec
from adfg_warp.validation import squeeze as sq
from adfg_warp.validation.six_axis import SixAxisConfig, validate_grasps

BALANCED = SixAxisConfig(squeeze="balanced")


def _qp(G: np.ndarray, driven: np.ndarray, total: float, low: float) -> tuple[np.ndarray, float]:
    """Reference: SLSQP on min |G f|² s.t. f_driven ≥ low, Σ f_driven = total, f_passive ≥ 0."""
    bounds = [(low, None) if d else (0.0, None) for d in driven]
    cons = [{"type": "eq", "fun": lambda f: f[driven].sum() - total}]
    x0 = np.where(driven, total / driven.sum(), 0.0)
    res = minimize(lambda f: np.sum((G @ f) ** 2), x0, jac=lambda f: 2 * G.T @ (G @ f), bounds=bounds,
                   constraints=cons, method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
    return res.x, float(res.fun)


def test_balance_forces_matches_a_qp_solver():
    rng = np.random.default_rng(3)
    B, C = 6, 7
    G = rng.normal(size=(B, 6, C))
    active = rng.random((B, C)) < 0.8
    driven = rng.random((B, C)) < 0.75
    active[:, 0] = driven[:, 0] = True
    f = sq.balance_forces(torch.as_tensor(G), torch.as_tensor(active), torch.as_tensor(driven), 10.0, 0.5,
                          iterations=3000).numpy()
    for b in range(B):
        a, d = active[b], (driven & active)[b]
        assert np.all(f[b, ~a] == 0)
        np.testing.assert_allclose(f[b, d].sum(), 10.0, rtol=1e-9)
        assert np.all(f[b, d] >= 0.5 - 1e-9) and np.all(f[b, a] >= -1e-12)
        _, best = _qp(G[b][:, a], d[a], 10.0, 0.5)
        assert np.sum((G[b] @ f[b]) ** 2) <= best * (1 + 1e-3) + 1e-9


def test_opposed_contacts_share_the_force():
    """Two contacts pressing a body from both sides along x cancel with equal forces; a third, on the same side as
    the first, takes the least the bound allows."""
    n = np.array([[1.0, 0, 0], [-1.0, 0, 0], [1.0, 0, 0]])
    p = np.array([[-1.0, 0, 0], [1.0, 0, 0], [-1.0, 0.1, 0]])
    G = torch.as_tensor(np.concatenate([n, np.cross(p, n)], axis=1).T[None])
    ones = torch.ones((1, 3), dtype=torch.bool)
    f = sq.balance_forces(G, ones, ones, 10.0, 1.0).numpy()[0]
    np.testing.assert_allclose(f, [4.0, 5.0, 1.0], atol=1e-6)


def test_project_forces_is_a_projection():
    rng = np.random.default_rng(0)
    v = torch.as_tensor(rng.normal(size=(50, 5)) * 3)
    driven = torch.as_tensor(rng.random((50, 5)) < 0.7)
    driven[:, 1] = True
    total, low = torch.full((50,), 4.0, dtype=torch.float64), torch.full((50,), 0.2, dtype=torch.float64)
    p = sq.project_forces(v, driven, total, low)
    again = sq.project_forces(p, driven, total, low)
    np.testing.assert_allclose(again.numpy(), p.numpy(), atol=1e-12)  # idempotent
    np.testing.assert_allclose(torch.where(driven, p, 0.0).sum(1).numpy(), 4.0, rtol=1e-12)
    assert bool(torch.all(torch.where(driven, p >= 0.2 - 1e-12, p >= 0.0)))
    for b in range(5):  # nearest feasible point: any other feasible point is farther
        d = driven[b].numpy()
        x = sq.project_forces(v[b:b + 1] + torch.as_tensor(rng.normal(size=(1, 5))), driven[b:b + 1],
                              total[:1], low[:1])
        assert (v[b] - p[b]).norm() <= (v[b] - x[0]).norm() + 1e-12
        assert d.any()


def _hand():
    spec = load_hand_spec("allegro")
    return spec, HandModel.from_spec(spec, "cpu", point_count=1)


def test_find_contacts_matches_primitive_sdf(device):
    spec, _ = _hand()
    model = HandModel.from_spec(spec, device, point_count=1)
    obj = sq.squeeze_object(_box("far").vertices, _box("far").faces, count=512)
    q = np.stack([ENCLOSE, PINCH]).astype(np.float32)
    index, value = sq.find_contacts(model, q, np.stack([obj.points] * 2))
    hand = hand_arrays_from_spec(spec)
    geometry = HandGeometry.from_arrays(
        link_count=hand.link_count, prim_link=hand.prim_link, prim_type=hand.prim_type, prim_X_link=hand.prim_X_link,
        prim_size=hand.prim_size, prim_pair=np.zeros((0, 2)), surface_link=[], anchor_func_offsets=[0, 0],
        anchor_grasp_count=0, contact_count=0, device="cpu")
    import warp as wp
    X = link_transforms(HandModel.from_spec(spec, "cpu", point_count=1), wp.array(q, dtype=float, device="cpu"))
    want = primitive_sdf(geometry, X, wp.array(np.stack([obj.points] * 2).astype(np.float32), dtype=wp.vec3))
    np.testing.assert_allclose(value.cpu().numpy(), want.min(axis=1), atol=1e-6)
    np.testing.assert_array_equal(index.cpu().numpy(), want.argmin(axis=1))


def test_torques_are_jacobian_transpose_forces(monkeypatch):
    """``_balanced``'s joint offsets times joint_ke equal Σ J_iᵀ f_i n_i for the forces it balanced (fixed here to
    known values), J_i by central finite differences of each contact point carried by its link."""
    from dataclasses import replace

    spec, model = _hand()
    tfk = TorchHandFK(model, dtype=torch.float64)
    far = _box("far")
    obj = sq.squeeze_object(far.vertices, far.faces, count=512)
    q = ENCLOSE.astype(np.float64)
    index, sdf = sq.find_contacts(model, q[None], obj.points[None])
    active = sdf[0].cpu().numpy() < BALANCED.squeeze_contact_gap
    assert active.sum() >= 2
    forces = np.where(active, 1.0 + np.arange(len(active)) * 0.25, 0.0)  # distinct known magnitudes
    monkeypatch.setattr(sq, "balance_forces", lambda G, act, drv, total, low: torch.as_tensor(forces[None]))
    cfg = replace(BALANCED, squeeze_max_offset=1e9)  # no scaling down
    got = (sq._balanced(model, tfk, q[None], [obj], cfg)[0] - layout.joints(q)) * cfg.joint_ke
    prim_link = model.prim_link.numpy()

    def frames(qq):
        pos, rot = tfk(torch.as_tensor(qq[None]))
        return pos[0].numpy(), rot[0].numpy()

    pos0, rot0 = frames(q)
    want = np.zeros(spec.dof_count)
    for c in np.nonzero(active)[0]:
        link, p = prim_link[c], obj.points[int(index[0, c])]
        local = rot0[link].T @ (p - pos0[link])
        J = np.zeros((3, spec.dof_count))
        for d in range(spec.dof_count):
            e = np.zeros_like(q)
            e[layout.JOINT_START + d] = 1e-6
            (pp, rp), (pm, rm) = frames(q + e), frames(q - e)
            J[:, d] = ((pp[link] + rp[link] @ local) - (pm[link] + rm[link] @ local)) / 2e-6
        want += J.T @ (forces[c] * -obj.normals[int(index[0, c])])
    assert np.abs(want).max() > 1e-3  # the contacts do load the joints
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_uniform_targets_are_the_flex_formula():
    spec = load_hand_spec("allegro")
    hand = hand_arrays_from_spec(spec)
    q = np.stack([ENCLOSE, OPEN]).astype(np.float32)
    got = sq.squeeze_targets(spec, q, None, None, SixAxisConfig(squeeze="uniform"))
    want = np.clip(layout.joints(q).astype(np.float64) + 0.5 * hand.flexion_dof, hand.joint_lower, hand.joint_upper)
    np.testing.assert_array_equal(got, want)


def test_balanced_targets_press_only_touching_fingers_and_are_deterministic():
    spec = load_hand_spec("allegro")
    far = _box("far")
    objects = [sq.squeeze_object(far.vertices, far.faces)]
    q = np.stack([ENCLOSE, OPEN, PINCH]).astype(np.float32)
    a = sq.squeeze_targets(spec, q, objects, np.zeros(3, np.int64), BALANCED)
    b = sq.squeeze_targets(spec, q, objects, np.zeros(3, np.int64), BALANCED)
    np.testing.assert_array_equal(a, b)
    delta = a - layout.joints(q)
    assert np.abs(delta[0]).max() > 0.01  # ENCLOSE touches: its fingers are driven
    np.testing.assert_allclose(delta[1], 0.0, atol=1e-6)  # OPEN touches nothing: every joint holds
    with pytest.raises(SimulationError, match="balanced squeeze needs"):
        sq.squeeze_targets(spec, q, None, None, BALANCED)


def test_max_offset_scales_every_force_of_a_grasp_together():
    """A grasp whose forces would move a joint by more than squeeze_max_offset gets the same target direction,
    shortened so that its largest offset is squeeze_max_offset."""
    spec = load_hand_spec("allegro")
    hand = hand_arrays_from_spec(spec)
    far = _box("far")
    objects, q = [sq.squeeze_object(far.vertices, far.faces)], ENCLOSE[None].astype(np.float32)
    small = sq.squeeze_targets(spec, q, objects, np.zeros(1, np.int64),
                               SixAxisConfig(squeeze="balanced", squeeze_force=2.0, squeeze_force_min=0.0))
    big = sq.squeeze_targets(spec, q, objects, np.zeros(1, np.int64),
                             SixAxisConfig(squeeze="balanced", squeeze_force=2000.0, squeeze_force_min=0.0,
                                           squeeze_max_offset=0.3))
    d_small, d_big = (small - layout.joints(q))[0], (big - layout.joints(q))[0]
    assert 0 < np.abs(d_small).max() < 0.3
    free = (big[0] > hand.joint_lower + 1e-6) & (big[0] < hand.joint_upper - 1e-6)
    assert np.abs(d_big[free]).max() <= 0.3 + 1e-9
    scale = 0.3 / np.abs(d_small).max()
    np.testing.assert_allclose(d_big[free], scale * d_small[free], atol=1e-6)


def test_bad_squeeze_keys_are_refused():
    with pytest.raises(ConfigError, match="six_axis.squeeze "):
        SixAxisConfig.from_dict({"squeeze": "tight"})
    with pytest.raises(ConfigError, match="squeeze_force "):
        SixAxisConfig.from_dict({"squeeze_force": 0})
    with pytest.raises(ConfigError, match="squeeze_press "):
        SixAxisConfig.from_dict({"squeeze_press": -0.1})
    with pytest.raises(ConfigError, match="squeeze_close_max "):
        SixAxisConfig.from_dict({"squeeze_close_max": 0})


@pytest.mark.parametrize("mode", ["balanced", "contact"])
def test_six_axis_runs_the_squeeze(mode):
    """validate_grasps drives the worlds to the mode's targets (the targets' determinism is tested above): a
    different settle motion from the uniform squeeze."""
    cfg = {"settle_time": 0.05, "phase_time": 0.02, "max_settle_displacement": 1.0, "max_settle_rotation_deg": 180.0}
    spec = load_hand_spec("allegro")
    q, obj = ENCLOSE[None], np.zeros(1, np.int64)
    a = validate_grasps(spec, [_box("far")], q, obj, {**cfg, "squeeze": mode}, "cpu")
    c = validate_grasps(spec, [_box("far")], q, obj, {**cfg, "squeeze": "uniform"}, "cpu")
    assert np.isfinite(a.settle_displacement[0]) and a.settle_displacement[0] != c.settle_displacement[0]


CONTACT = SixAxisConfig(squeeze="contact", squeeze_press=0.15, squeeze_close_max=0.6)


def test_fingers_are_the_chains_below_the_palm():
    _, model = _hand()
    tfk = TorchHandFK(model, dtype=torch.float64)
    finger = sq.finger_of_link(tfk.link_parent, sq.driven_links(tfk))
    names = model.link_names
    assert finger[names.index("palm")] == -1
    for prefix in ("ff", "mf", "rf", "th"):
        links = [i for i, n in enumerate(names) if n.startswith(prefix + "_")]
        assert len(links) == 5 and {int(finger[i]) for i in links} == {names.index(prefix + "_base")}


def _finger_gap(spec, q, obj, finger_prims):
    """Smallest primitive SDF of each finger over the object samples, [B, fingers] (the reference search)."""
    _, sdf = sq.find_contacts(HandModel.from_spec(spec, "cpu", point_count=1), q, np.stack([obj.points] * len(q)))
    sdf = sdf.cpu().numpy()
    return np.stack([sdf[:, p].min(axis=1) for p in finger_prims], axis=1)


def test_contact_targets_stop_each_finger_at_the_surface_then_press():
    """Every finger's target is where it reaches the object (its smallest primitive SDF over the object samples is
    0, within the interpolation error; it is apart one closing step before) plus the press; fingers touching at the
    grasp get the press alone; non-flexion joints hold; the same input gives the same targets."""
    spec, model = _hand()
    hand = hand_arrays_from_spec(spec)
    tfk = TorchHandFK(model, dtype=torch.float64)
    finger = sq.finger_of_link(tfk.link_parent, sq.driven_links(tfk))
    prim_finger = finger[model.prim_link.numpy()]
    roots = sorted(set(prim_finger[prim_finger >= 0].tolist()))
    far = _box("far")
    obj = sq.squeeze_object(far.vertices, far.faces)
    q = np.stack([ENCLOSE, OPEN]).astype(np.float32)
    q[1, layout.JOINT_START:] += 0.3 * hand.flexion_dof.astype(np.float32)  # the fingers nearer the box
    got = sq.squeeze_targets(spec, q, [obj], np.zeros(2, np.int64), CONTACT)
    np.testing.assert_array_equal(got, sq.squeeze_targets(spec, q, [obj], np.zeros(2, np.int64), CONTACT))
    flex = hand.flexion_dof
    dof_finger = sq.finger_of_dof(hand, finger)
    free = (got > hand.joint_lower + 1e-6) & (got < hand.joint_upper - 1e-6)
    offset = (got - layout.joints(q)) * flex  # closing along each joint's inward flexion
    np.testing.assert_array_equal((got - layout.joints(q))[:, flex == 0], 0.0)
    gap0 = _finger_gap(spec, q, obj, [prim_finger == r for r in roots])
    reached = q.copy().astype(np.float64)
    before = q.copy().astype(np.float64)
    closing = np.zeros((2, len(roots)))
    for j, r in enumerate(roots):
        joints = (dof_finger == r) & (flex != 0)
        at = offset[:, joints][np.arange(2), free[:, joints].argmax(axis=1)] - CONTACT.squeeze_press
        closing[:, j] = at
        for d in np.nonzero(joints)[0]:
            col = layout.JOINT_START + d
            reached[:, col] = np.clip(q[:, col] + at * flex[d], hand.joint_lower[d], hand.joint_upper[d])
            before[:, col] = np.clip(q[:, col] + (at - sq.CLOSE_STEP) * flex[d], hand.joint_lower[d],
                                     hand.joint_upper[d])
    touching = gap0 <= 0
    assert touching[0].any() and not touching[1].all()
    np.testing.assert_allclose(closing[touching], 0.0, atol=1e-9)  # touching fingers: the press alone
    moved = ~touching & (closing < CONTACT.squeeze_close_max - 1e-9)
    assert moved.any()
    gap_at = _finger_gap(spec, reached.astype(np.float32), obj, [prim_finger == r for r in roots])
    gap_before = _finger_gap(spec, before.astype(np.float32), obj, [prim_finger == r for r in roots])
    assert np.all(np.abs(gap_at[moved]) < 1.5e-3)  # at the surface (linear interpolation between steps)
    assert np.all(gap_before[moved] > 0)  # not yet one step earlier
    far = ~touching & ~moved  # closed the whole squeeze_close_max: they must never have reached the object
    assert far.any() and np.all(gap_at[far] > 0)
    with pytest.raises(SimulationError, match="contact squeeze needs"):
        sq.squeeze_targets(spec, q, None, None, CONTACT)
