"""Grasp-parameter layout helpers: slices of ``q``, building ``q`` and random wrist rotations (NumPy and torch).

``q`` has shape ``[grasp_count, 3 + 6 + dof]`` (docs/conventions.md): wrist translation [m], the first two columns of
the wrist rotation matrix, then the independent joint angles [rad]. Use these helpers instead of magic slices.
The 6-D rotation conversions live in :mod:`adfg_warp.rotations` (re-exported here).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adfg_warp.kernels.fk import Q_JOINT_START
from adfg_warp.rotations import is_torch, matrix_to_rot6d, quat_to_matrix
from adfg_warp.rotations import rot6d_to_matrix as rot6d_to_matrix  # re-exported: q's 6-D block → matrix

TRANSLATION = slice(0, 3)
"""Columns of the wrist translation [m]."""
ROTATION = slice(3, 9)
"""Columns of the 6-D wrist rotation ``[a_x, a_y, a_z, b_x, b_y, b_z]`` (``a = R[:, 0]``, ``b = R[:, 1]``)."""
JOINT_START = Q_JOINT_START
"""First column of the joint angles (defined once, in ``kernels/fk.py``, which the FK kernel reads)."""


def q_width(dof_count: int) -> int:
    """Number of columns of ``q`` for a hand with ``dof_count`` independent joints."""
    return JOINT_START + int(dof_count)


def joint_slice(dof_count: int) -> slice:
    """Columns of the joint angles [rad] for a hand with ``dof_count`` independent joints."""
    return slice(JOINT_START, JOINT_START + int(dof_count))


def translation(q: Any) -> Any:
    """Wrist translations ``[..., 3]`` [m] of ``q`` (NumPy array or torch tensor; a view)."""
    return q[..., TRANSLATION]


def rotation6d(q: Any) -> Any:
    """6-D rotations ``[..., 6]`` of ``q`` (a view)."""
    return q[..., ROTATION]


def joints(q: Any) -> Any:
    """Joint angles ``[..., dof]`` [rad] of ``q`` (a view)."""
    return q[..., JOINT_START:]


def make_q(translation: Any, rotation: Any, joint_angles: Any) -> Any:
    """Build ``q [B, 9 + dof]`` from translations ``[B, 3]`` [m], rotation matrices ``[B, 3, 3]`` and joint angles
    ``[B, dof]`` [rad]. Returns a torch tensor when the inputs are tensors, else a float32 NumPy array."""
    if is_torch(translation):
        import torch

        return torch.cat([translation, matrix_to_rot6d(rotation), joint_angles], dim=-1)
    t = np.asarray(translation, dtype=np.float64).reshape(-1, 3)
    r = np.asarray(rotation, dtype=np.float64).reshape(-1, 3, 3)
    j = np.asarray(joint_angles, dtype=np.float64).reshape(t.shape[0], -1)
    return np.concatenate([t, matrix_to_rot6d(r), j], axis=-1).astype(np.float32)


def random_rotations(count: int, seed: int = 0) -> np.ndarray:
    """``count`` uniformly random rotation matrices ``[count, 3, 3]`` (float64), deterministic by ``seed``."""
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=(count, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return quat_to_matrix(quat)
