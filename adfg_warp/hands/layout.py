"""Grasp-parameter layout helpers: slices of ``q`` and the 6-D rotation ↔ matrix conversion (NumPy and torch).

``q`` has shape ``[grasp_count, 3 + 6 + dof]`` (docs/conventions.md): wrist translation [m], the first two columns of
the wrist rotation matrix, then the independent joint angles [rad]. Use these helpers instead of magic slices.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adfg_warp.rotations import quat_to_matrix

TRANSLATION = slice(0, 3)
"""Columns of the wrist translation [m]."""
ROTATION = slice(3, 9)
"""Columns of the 6-D wrist rotation ``[a_x, a_y, a_z, b_x, b_y, b_z]`` (``a = R[:, 0]``, ``b = R[:, 1]``)."""
JOINT_START = 9
"""First column of the joint angles."""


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


def _is_torch(x: Any) -> bool:
    return type(x).__module__.startswith("torch")


def rot6d_to_matrix(r6: Any) -> Any:
    """6-D representation ``[..., 6]`` → rotation matrices ``[..., 3, 3]`` by Gram–Schmidt (NumPy or torch, autograd ok)."""
    if _is_torch(r6):
        import torch

        a, b = r6[..., 0:3], r6[..., 3:6]
        e1 = a / torch.linalg.norm(a, dim=-1, keepdim=True)
        b = b - (e1 * b).sum(-1, keepdim=True) * e1
        e2 = b / torch.linalg.norm(b, dim=-1, keepdim=True)
        e3 = torch.cross(e1, e2, dim=-1)
        return torch.stack([e1, e2, e3], dim=-1)
    r6 = np.asarray(r6)
    a, b = r6[..., 0:3], r6[..., 3:6]
    e1 = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b - (e1 * b).sum(-1, keepdims=True) * e1
    e2 = b / np.linalg.norm(b, axis=-1, keepdims=True)
    e3 = np.cross(e1, e2)
    return np.stack([e1, e2, e3], axis=-1)


def matrix_to_rot6d(matrix: Any) -> Any:
    """Rotation matrices ``[..., 3, 3]`` → 6-D representation ``[..., 6]`` (the first two columns)."""
    if _is_torch(matrix):
        import torch

        return torch.cat([matrix[..., :, 0], matrix[..., :, 1]], dim=-1)
    matrix = np.asarray(matrix)
    return np.concatenate([matrix[..., :, 0], matrix[..., :, 1]], axis=-1)


def make_q(translation: Any, rotation: Any, joint_angles: Any) -> Any:
    """Build ``q [B, 9 + dof]`` from translations ``[B, 3]`` [m], rotation matrices ``[B, 3, 3]`` and joint angles
    ``[B, dof]`` [rad]. Returns a torch tensor when the inputs are tensors, else a float32 NumPy array."""
    if _is_torch(translation):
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
