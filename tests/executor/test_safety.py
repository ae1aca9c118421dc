"""The safety layer refuses out-of-limit, too-fast, out-of-workspace and non-finite commands (each), and the
watchdog stops an overrunning motion."""

from __future__ import annotations

import numpy as np
import pytest

from adfg_warp.executor.driver import ArmLimits
from adfg_warp.executor.safety import Refusal, SafetyLimits, Watchdog, check_arm, check_hand, check_wrist

ARM = ArmLimits(np.full(6, -np.pi), np.full(6, np.pi), np.full(6, 1.0), tuple(f"j{i}" for i in range(6)))
BOX = SafetyLimits((-0.5, -0.5, 0.0), (0.5, 0.5, 0.8), 3.0)


def _pose(p):
    T = np.eye(4)
    T[:3, 3] = p
    return T


def test_accepts_a_safe_command():
    check_arm(np.full(6, 0.5), np.zeros(6), 1.0, ARM)
    check_wrist(_pose([0.3, 0.0, 0.2]), BOX)
    check_hand(np.zeros(3), -np.ones(3), np.ones(3))


def test_refuses_joint_out_of_limits():
    q = np.zeros(6)
    q[2] = 3.5
    with pytest.raises(Refusal, match="joint j2 = 3.5000 rad outside"):
        check_arm(q, q, 10.0, ARM)


def test_refuses_too_fast():
    with pytest.raises(Refusal, match="j0 would move at 2.000 rad/s"):
        check_arm(np.array([1.0, 0, 0, 0, 0, 0]), np.zeros(6), 0.5, ARM)


def test_refuses_out_of_workspace():
    with pytest.raises(Refusal, match="outside the workspace box"):
        check_wrist(_pose([0.3, 0.0, -0.05]), BOX)
    with pytest.raises(Refusal, match="outside the workspace box"):
        check_wrist(_pose([0.9, 0.0, 0.3]), BOX)


@pytest.mark.parametrize("which", ["arm", "wrist", "hand", "duration"])
def test_refuses_nan(which):
    with pytest.raises(Refusal, match="non-finite"):
        if which == "arm":
            check_arm(np.array([0, np.nan, 0, 0, 0, 0]), np.zeros(6), 1.0, ARM)
        elif which == "wrist":
            check_wrist(_pose([0.3, np.nan, 0.2]), BOX)
        elif which == "hand":
            check_hand(np.array([0.0, np.inf, 0.0]), -np.ones(3), np.ones(3))
        else:
            check_arm(np.zeros(6), np.zeros(6), float("nan"), ARM)


def test_refuses_hand_out_of_limits_and_non_rotation():
    with pytest.raises(Refusal, match="dof 1 = 1.5000 rad outside"):
        check_hand(np.array([0.0, 1.5, 0.0]), -np.ones(3), np.ones(3))
    T = _pose([0.3, 0.0, 0.2])
    T[0, 0] = 2.0
    with pytest.raises(Refusal, match="not a rotation"):
        check_wrist(T, BOX)


def test_watchdog_on_the_driver_clock():
    clock = iter([0.0, 5.0, 0.0, 0.5])
    with pytest.raises(TimeoutError, match="approach took 5.00 s"):
        with Watchdog("approach", 2.0, lambda: next(clock)):
            pass
    with Watchdog("lift", 2.0, lambda: next(clock)):
        pass
