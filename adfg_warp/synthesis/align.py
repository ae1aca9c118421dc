"""Axis-alignment geometry of the initialization (NumPy): frames from GF/FA axes and rotation jitter."""

from __future__ import annotations

import numpy as np


def _normalize(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-12)


def axis_frame(gf: np.ndarray, fa: np.ndarray) -> np.ndarray:
    """Orthonormal frames ``[..., 3, 3]`` with columns (GF, FA⊥, GF × FA⊥), where FA⊥ is FA with its GF component
    removed. When FA is (nearly) parallel to GF, any axis orthogonal to GF is used for FA⊥."""
    gf = _normalize(np.asarray(gf, dtype=np.float64))
    fa = np.asarray(fa, dtype=np.float64)
    fa_perp = fa - (fa * gf).sum(-1, keepdims=True) * gf
    degenerate = np.linalg.norm(fa_perp, axis=-1) < 1e-6
    if np.any(degenerate):
        helper = np.where(np.abs(gf[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
        alt = helper - (helper * gf).sum(-1, keepdims=True) * gf
        fa_perp = np.where(degenerate[..., None], alt, fa_perp)
    fa_perp = _normalize(fa_perp)
    return np.stack([gf, fa_perp, np.cross(gf, fa_perp)], axis=-1)


def align_rotation(gf_hand: np.ndarray, fa_hand: np.ndarray, gf_obj: np.ndarray, fa_obj: np.ndarray) -> np.ndarray:
    """Rotation ``R [..., 3, 3]`` (hand frame → object frame) that maps the hand GF axis exactly onto the object GF
    axis and then the hand FA axis onto the object FA axis within the plane orthogonal to GF."""
    return axis_frame(gf_obj, fa_obj) @ np.swapaxes(axis_frame(gf_hand, fa_hand), -1, -2)


def axis_angle_matrix(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices ``[B, 3, 3]`` about unit axes ``[B, 3]`` by ``angle [B]`` [rad] (Rodrigues)."""
    axis = _normalize(np.asarray(axis, dtype=np.float64))
    angle = np.asarray(angle, dtype=np.float64)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    return np.stack([
        np.stack([t * x * x + c, t * x * y - s * z, t * x * z + s * y], -1),
        np.stack([t * x * y + s * z, t * y * y + c, t * y * z - s * x], -1),
        np.stack([t * x * z - s * y, t * y * z + s * x, t * z * z + c], -1),
    ], axis=-2)
