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
