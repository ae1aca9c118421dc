"""The robot driver protocol: everything the executor asks of an arm + hand + cameras, so that a lab writes one
file (a class with these methods) for its hardware and runs ``adfg-warp execute`` unchanged.

Conventions: SI units; poses are 4×4 float64 matrices in the world frame (z up, the table top at
``table_height``); the wrist frame is the hand's root link frame of its spec (docs/conventions.md); hand joints
follow the spec's dof order. The driver owns IK and trajectories: the executor asks :meth:`RobotDriver.solve_ik`
for the arm joints of a wrist pose, checks them (:mod:`adfg_warp.executor.safety`), then commands the motion.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class CameraFrame:
    """One depth view as a point cloud."""

    name: str
    """View name (the MCAP topic is ``/camera/<name>/points``)."""
    points: np.ndarray
    """Returns in the world frame [m], shape [N, 3] float32 (missing returns left out)."""
    intrinsics: np.ndarray
    """3×3 pinhole matrix."""
    extrinsics: np.ndarray
    """Camera-to-world pose, 4×4 (OpenCV camera axes)."""
    width: int
    height: int


@dataclass(frozen=True)
class JointState:
    """Measured joints."""

    arm: np.ndarray
    """Arm joint positions [rad], [arm dof]."""
    hand: np.ndarray
    """Hand joint positions [rad], [hand dof] (spec order)."""


@dataclass(frozen=True)
class ArmLimits:
    """What the safety layer checks arm commands against."""

    lower: np.ndarray
    """Joint position lower limits [rad]."""
    upper: np.ndarray
    """Joint position upper limits [rad]."""
    velocity: np.ndarray
    """Joint speed limits [rad/s]."""
    names: tuple[str, ...]


@runtime_checkable
class RobotDriver(Protocol):
    """An arm carrying a hand, depth cameras and optional force sensors."""

    arm_limits: ArmLimits
    hand_lower: np.ndarray
    """Hand joint lower limits [rad] (spec order)."""
    hand_upper: np.ndarray
    table_height: float
    """Height of the table top [m]."""
    supports: list[tuple[float, float, float, float, float, float]]
    """What the object stands on in this trial (read after :meth:`begin_trial`): boxes standing on the table,
    ``(x, y, top height, half-length, half-width, yaw)`` [m, rad] (:mod:`~adfg_warp.executor.supports`); empty: on
    the table. Segmentation removes their points, the support check refuses hand points near them. A driver
    written before this attribute gives ``pedestal`` instead, the one post ``(x, y, top height, half-width)``
    [m] or ``None``, read as one square box (:func:`~adfg_warp.executor.supports.boxes_of`)."""

    def begin_trial(self, trial: int) -> None:
        """Get ready for trial ``trial`` (simulation: place the object at the random pose of this trial's own seed;
        hardware: wait for the operator; replay: move to that trial of the log)."""

    def now(self) -> float:
        """Driver clock [s] (log timestamps)."""

    def joint_state(self) -> JointState: ...

    def wrist_pose(self) -> np.ndarray:
        """Measured wrist pose, 4×4."""

    def link_poses(self) -> dict[str, np.ndarray]:
        """World pose of every arm link (and of anything else the driver knows, e.g. the simulated object) for
        the log's frame tree; may be empty."""

    def capture(self) -> list[CameraFrame]:
        """One frame of every camera."""

    def forces(self) -> dict[str, float]:
        """Force readings [N] by sensor name (``functional``: the functional-part sensor); empty without sensors."""

    def solve_ik(self, wrist: np.ndarray, seed: np.ndarray | None = None) -> np.ndarray | None:
        """Arm joints that reach ``wrist`` (4×4), near ``seed`` (default: the current joints), or ``None`` when
        out of reach."""

    def move_arm(self, arm_q: np.ndarray, duration: float) -> None:
        """Move to ``arm_q`` in ``duration`` seconds; return when there (or raise ``TimeoutError``)."""

    def move_hand(self, hand_q: np.ndarray, duration: float) -> None:
        """Drive the hand joints to ``hand_q`` in ``duration`` seconds."""

    def wait(self, seconds: float) -> None:
        """Let ``seconds`` pass (hardware: sleep; simulation: step)."""

    def stop(self) -> None:
        """Stop every motion now and hold position (safe to call twice and after an error)."""
