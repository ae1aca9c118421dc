"""The safety layer, consulted before every command: finite values, joint position and velocity limits, the wrist
inside the workspace box, and a watchdog per motion. A refused command raises :class:`Refusal` (the pipeline logs
the reason and stops the driver); nothing reaches the driver unchecked.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from adfg_warp.errors import AdfgError


class Refusal(AdfgError):
    """A command the safety layer will not send; the message says which check failed."""


@dataclass(frozen=True)
class SafetyLimits:
    """Workspace and timing bounds (``configs/executor.yaml`` → ``safety``)."""

    workspace_lower: tuple[float, float, float]
    """Lower corner of the box the wrist must stay in [m], world frame."""
    workspace_upper: tuple[float, float, float]
    watchdog: float
    """A motion taking longer than its duration × this factor (plus 1 s) is stopped [-]."""


def check_finite(what: str, values) -> None:
    values = np.asarray(values, dtype=np.float64)
    if not np.all(np.isfinite(values)):
        raise Refusal(f"refused {what}: non-finite value(s) at index {np.flatnonzero(~np.isfinite(values)).tolist()}")


def check_wrist(wrist: np.ndarray, limits: SafetyLimits) -> None:
    """Finite 4×4 pose with a rotation part and its position inside the workspace box."""
    check_finite("wrist pose", wrist)
    R = np.asarray(wrist)[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-4):
        raise Refusal("refused wrist pose: its 3×3 block is not a rotation")
    p = np.asarray(wrist)[:3, 3]
    lo, hi = np.asarray(limits.workspace_lower), np.asarray(limits.workspace_upper)
    if np.any(p < lo) or np.any(p > hi):
        raise Refusal(f"refused wrist pose: position {np.round(p, 4).tolist()} outside the workspace box "
                      f"{lo.tolist()}..{hi.tolist()} m")


def check_arm(q: np.ndarray, q_now: np.ndarray, duration: float, arm_limits) -> None:
    """Finite joints within position limits, reached within the speed limits in ``duration`` seconds."""
    check_finite("arm command", q)
    check_finite("arm duration", [duration])
    if duration <= 0:
        raise Refusal(f"refused arm command: duration {duration} s must be > 0")
    q = np.asarray(q, np.float64)
    bad = np.flatnonzero((q < arm_limits.lower) | (q > arm_limits.upper))
    if len(bad):
        j = int(bad[0])
        raise Refusal(f"refused arm command: joint {arm_limits.names[j]} = {q[j]:.4f} rad outside "
                      f"[{arm_limits.lower[j]:.4f}, {arm_limits.upper[j]:.4f}]")
    speed = np.abs(q - np.asarray(q_now, np.float64)) / duration
    fast = np.flatnonzero(speed > arm_limits.velocity)
    if len(fast):
        j = int(fast[0])
        raise Refusal(f"refused arm command: joint {arm_limits.names[j]} would move at {speed[j]:.3f} rad/s, above "
                      f"its limit {arm_limits.velocity[j]:.3f} rad/s (lengthen the motion)")


def check_hand(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    """Finite hand targets within the joint limits (callers clamp first; this catches what was not clamped)."""
    check_finite("hand command", q)
    bad = np.flatnonzero((np.asarray(q) < lower - 1e-6) | (np.asarray(q) > upper + 1e-6))
    if len(bad):
        j = int(bad[0])
        raise Refusal(f"refused hand command: dof {j} = {float(q[j]):.4f} rad outside [{lower[j]:.4f}, {upper[j]:.4f}]")


class Watchdog:
    """Time limit of one motion on the driver's clock (wall time on hardware, simulated time in simulation):
    ``with Watchdog(name, seconds, driver.now): driver.move_…`` raises ``TimeoutError`` after a motion that
    overran (the caller stops the driver)."""

    def __init__(self, name: str, limit_s: float, clock=time.monotonic):
        self.name, self.limit, self.clock = name, limit_s, clock

    def __enter__(self):
        self.t0 = self.clock()
        return self

    def __exit__(self, kind, exc, tb):
        took = self.clock() - self.t0
        if kind is None and took > self.limit:
            raise TimeoutError(f"watchdog: {self.name} took {took:.2f} s, limit {self.limit:.2f} s")
        return False
