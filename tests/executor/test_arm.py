"""The simulated arm: Newton's FK of the UR5e chain matches the Denavit-Hartenberg product in NumPy, and the
Newton IK reaches poses of the workspace (and says so when it cannot)."""

from __future__ import annotations

import numpy as np
import pytest

from adfg_warp.executor.arm import HOME, Arm, dh_forward


@pytest.fixture(scope="module")
def arm():
    mount = np.eye(4)
    mount[:3, 3] = [0.0, 0.0, 0.03]
    return Arm(base=np.eye(4), mount=mount)


def test_fk_matches_dh_reference(arm):
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = HOME + rng.normal(0.0, 0.5, 6)
        for got, ref in zip(arm.link_poses(q), dh_forward(q, arm.mount)):
            np.testing.assert_allclose(got, ref, atol=2e-6)
    # the published UR5e reach at zero angles: the flange sits at x = a2 + a3, y = -(d4 + d6), z = d1 - d5
    flange = dh_forward(np.zeros(6))[6]
    np.testing.assert_allclose(flange[:3, 3], [-0.8172, -0.2329, 0.0628], atol=1e-4)


def test_ik_reaches_and_refuses(arm):
    rng = np.random.default_rng(1)
    target = dh_forward(HOME + rng.normal(0.0, 0.4, 6), arm.mount)[6]
    q = arm.solve(target)
    assert q is not None
    got = arm.link_poses(q)[6]
    assert np.linalg.norm(got[:3, 3] - target[:3, 3]) < 1e-3
    again = arm.solve(target)
    np.testing.assert_array_equal(q, again)  # deterministic
    far = np.eye(4)
    far[:3, 3] = [2.0, 0.0, 0.3]  # beyond the 0.85 m reach
    assert arm.solve(far) is None
