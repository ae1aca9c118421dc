"""The simulated driver's set-up: the post narrower than the object's underside, the object's centre of mass over
it, trials that draw their pose and noise from their own seed, and the minimum-jerk lift profile."""

from __future__ import annotations

import numpy as np
import pytest

from adfg_warp.executor.sim_driver import min_jerk, post_half_width


def _box(sx, sy, sz):
    import trimesh

    m = trimesh.creation.box(extents=(sx, sy, sz))
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)


def test_post_half_width_of_a_box_and_a_lying_cylinder():
    import trimesh

    V, _ = _box(0.06, 0.03, 0.1)
    # standing on its 6 × 3 cm face: the underside's narrowest width is 3 cm → half 15 mm, half of it 7.5 mm
    assert post_half_width(V, [np.eye(3)], band=0.005, share=0.5, lower=0.004, upper=0.012) == pytest.approx(0.0075)
    # the smallest over the resting rotations: on its side (turned about x) the underside is 6 × 10 cm
    turn = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    assert post_half_width(V, [turn], band=0.005, share=0.5, lower=0.004, upper=0.05) == pytest.approx(0.015)
    assert post_half_width(V, [turn, np.eye(3)], band=0.005, share=0.5, lower=0.004, upper=0.05) == \
        pytest.approx(0.0075)
    # a 19 mm cylinder lying on its side: the vertices within 5 mm of its bottom span 2·sqrt(r² − (r − 5 mm)²)
    cyl = trimesh.creation.cylinder(radius=0.0095, height=0.1, sections=720)
    lying = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])  # its axis along x
    r, band = 0.0095, 0.005
    half = np.sqrt(r**2 - (r - band) ** 2)
    got = post_half_width(np.asarray(cyl.vertices), [lying], band=band, share=0.5, lower=0.001, upper=0.012)
    assert got == pytest.approx(0.5 * half, abs=0.5 * r * 2 * np.pi / 720)  # within one section's arc
    # clamped to the smallest stable stand and to the configured post
    assert post_half_width(np.asarray(cyl.vertices), [lying], band=band, share=0.5, lower=0.006, upper=0.012) == 0.006
    V, _ = _box(0.2, 0.2, 0.1)
    assert post_half_width(V, [np.eye(3)], band=0.005, share=0.5, lower=0.004, upper=0.012) == 0.012


def test_min_jerk_profile_and_its_second_derivative():
    tau = np.linspace(0.0, 1.0, 2001)
    s, acc = min_jerk(tau)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0) and np.all(np.diff(s) >= 0)
    h = tau[1] - tau[0]
    fd = (s[2:] - 2 * s[1:-1] + s[:-2]) / h**2  # central second difference
    np.testing.assert_allclose(acc[1:-1], fd, atol=1e-4)
    assert acc[0] == 0.0 and acc[-1] == pytest.approx(0.0, abs=1e-9)


@pytest.fixture(scope="module")
def driver():
    from adfg_warp.config import load_stage_config
    from adfg_warp.executor.sim_driver import SimDriver
    from adfg_warp.hands.spec import load_hand_spec
    from adfg_warp.objects.generators import generate

    cfg = load_stage_config("executor")["sim"]
    return SimDriver(load_hand_spec("allegro"), generate("lotion_bottle", 3).scaled(0.15), cfg, seed=5)


def test_object_stands_over_the_post_centre_of_mass_on_top(driver):
    x, y, top, half = driver.pedestal
    assert 0.004 <= half <= 0.012
    for k in range(4):
        driver.begin_trial(k)
        T = driver.object_pose()
        V = driver.asset.vertices @ T[:3, :3].T + T[:3, 3]
        com = T[:3, :3] @ driver.com + T[:3, 3]
        assert V[:, 2].min() == pytest.approx(top)  # resting on the post's top
        assert max(abs(com[0] - x), abs(com[1] - y)) <= half + 1e-12  # its centre of mass above the post's top


def test_trial_pose_and_noise_come_from_the_trial_seed(driver):
    driver.begin_trial(2)
    pose, cloud = driver.object_pose().copy(), driver.capture()[0].points
    for k in (0, 1, 3):
        driver.begin_trial(k)
        driver.capture()
    driver.begin_trial(2)  # after other trials, trial 2 is drawn again exactly
    np.testing.assert_array_equal(driver.object_pose(), pose)
    np.testing.assert_array_equal(driver.capture()[0].points, cloud)
    driver.begin_trial(3)
    assert not np.allclose(driver.object_pose(), pose)


class _Recorder:
    """Stands in for the contact simulation: records each advance's steps and external force."""

    def __init__(self):
        self.calls = []

    def advance(self, steps, force, sample_func=False):
        self.calls.append((steps, None if force is None else np.asarray(force, np.float64)[0].copy()))
        return np.zeros((1, 1))


def test_hand_targets_interpolate_and_the_lift_adds_the_wrists_inertial_force(driver, monkeypatch):
    from adfg_warp.executor.arm import HOME
    from adfg_warp.executor.sim_driver import CHUNK_STEPS, GRAVITY

    driver.begin_trial(0)
    targets = []
    monkeypatch.setattr(driver, "_set_targets", lambda q: targets.append(np.asarray(q, np.float64).copy()))
    driver.sim, driver.lifted = _Recorder(), False
    q0 = driver.hand_q.copy()
    q1 = np.clip(q0 + 0.2, driver.hand_lower, driver.hand_upper)
    driver.move_hand(q1, 5 * CHUNK_STEPS * driver.dt)  # five chunks: the targets move linearly to q1
    assert len(targets) == 5
    for k, t in enumerate(targets, start=1):
        np.testing.assert_allclose(t, q0 + (q1 - q0) * k / 5)
    assert all(f is None for _, f in driver.sim.calls)  # not lifted: no load yet

    driver.sim.calls.clear()
    driver.arm.q = HOME.copy()
    start = driver.wrist_pose()
    target = HOME.copy()
    target[1] -= 0.1  # the shoulder lifts the wrist
    duration = 0.5
    driver.move_arm(target, duration)
    steps = int(round(duration / driver.dt))
    travel = driver.wrist_pose()[:3, 3] - start[:3, 3]
    R = driver.wrist_pose()[:3, :3]
    m = driver.physics.object_mass
    assert sum(n for n, _ in driver.sim.calls) == steps
    lo = 0
    for n, f in driver.sim.calls:
        _, acc = min_jerk(np.array((lo + 0.5 * n) / steps))
        a = travel * float(acc) / duration**2
        np.testing.assert_allclose(f, R.T @ (m * (np.array([0.0, 0.0, -GRAVITY]) - a)), rtol=1e-5, atol=1e-5)
        lo += n
    # the wrist starts and ends at rest: the inertial impulses cancel over the motion
    impulse = sum(n * driver.dt * (R @ f - m * np.array([0.0, 0.0, -GRAVITY])) for n, f in driver.sim.calls)
    assert np.linalg.norm(impulse) < 1e-3 * m * np.linalg.norm(travel) / duration


def test_two_posts_turn_and_move_with_the_object(driver):
    """``sim.support=two_posts``: the same trial poses as on the post; each trial's posts touch the object's surface
    (their tops where it is lowest over them) and hold it (its centre of mass over their contacts)."""
    from adfg_warp.executor import supports as sp
    from adfg_warp.executor.sim_driver import SimDriver

    two = SimDriver(driver.spec, driver.asset, {**driver.cfg, "support": "two_posts"}, seed=5)
    assert two.pedestal is None and sorted(len(b) for b in two.fitted) == [1, 1, 2]  # one resting pose on two
    P = sp.surface_points(driver.asset.vertices, driver.asset.faces)
    sizes = []
    for k in range(6):
        driver.begin_trial(k)
        two.begin_trial(k)
        T = two.object_pose()
        np.testing.assert_array_equal(T, driver.object_pose())
        W = P @ T[:3, :3].T + T[:3, 3]
        for box in two.supports:
            u, v = sp._local(W, box)
            over = (np.abs(u) <= box[3]) & (np.abs(v) <= box[4])
            assert W[over, 2].min() == pytest.approx(box[2], abs=1e-9)
        if len(two.supports) == 2:  # (the single post under the centre of mass where two would not hold it)
            assert sp.stable(W, two.supports, T[:3, :3] @ two.com + T[:3, 3])
        sizes.append(len(two.supports))
    assert 1 in sizes and 2 in sizes


def test_an_unknown_support_is_one_clear_error(driver):
    from adfg_warp.errors import ConfigError
    from adfg_warp.executor.sim_driver import SimDriver

    with pytest.raises(ConfigError, match="sim.support = 'table'.*post, two_posts, vblock"):
        SimDriver(driver.spec, driver.asset, {**driver.cfg, "support": "table"})
