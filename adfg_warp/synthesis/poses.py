"""Pregrasp and squeeze poses of a grasp, from its parameters ``q`` and the hand spec (DexGraspBench's three poses).

* **squeeze**: the wrist of the grasp; the finger joints at the targets our own six-axis test squeezes towards
  (``six_axis.squeeze`` of ``configs/validation.yaml``, computed by the one function the test uses,
  :func:`adfg_warp.validation.squeeze.squeeze_targets`: ``contact`` (the default), each finger closed until it
  reaches the object, then ``squeeze_press`` beyond; ``uniform``, every inward-flexion joint closed by
  ``six_axis.flex_extra``; ``balanced``, the per-grasp target whose contact forces cancel on the object).
* **pregrasp**: every inward-flexion joint opened by :data:`PREGRASP_OPEN` (clamped to the limits) and the wrist
  backed off along the hand's approach direction (palm → grasp centre, the direction the initialization approaches
  the object in) by the smallest of :data:`BACK_OFFS` at which no object surface sample lies deeper than
  :data:`PREGRASP_TOLERANCE` inside a hand collision primitive (the primitive-SDF kernel, ``kernels/primitives.py``);
  when none is free, the largest, and its penetration is reported.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
import warp as wp

from adfg_warp.energy import HandGeometry, primitive_sdf
from adfg_warp.errors import HandSpecError
from adfg_warp.hands import layout
from adfg_warp.hands.spec import HandSpec
from adfg_warp.hands.torch_fk import TorchHandFK
from adfg_warp.rotations import matrix_to_quat
from adfg_warp.usd.hand_arrays import HandArrays, hand_arrays_from_spec
from adfg_warp.validation.squeeze import SURFACE_SAMPLES, squeeze_object, squeeze_targets, uniform_targets

PREGRASP_OPEN = 0.3
"""Opening of every inward-flexion joint at the pregrasp [rad] (BODex's example files open by 0.19–0.67, mean 0.33)."""
BACK_OFFS = (0.005, 0.01, 0.02, 0.03, 0.05)
"""Wrist retreats tried for the pregrasp, smallest first [m]."""
PREGRASP_TOLERANCE = 0.001
"""Largest accepted depth of an object surface sample inside the hand at the pregrasp [m]."""
OBJECT_SAMPLES = SURFACE_SAMPLES
"""Object surface samples the pregrasp is checked against (those the balanced squeeze searches contacts among)."""


class GraspPoses(NamedTuple):
    """The three poses of ``B`` grasps, each ``[B, 9 + dof]`` in the layout of ``q`` (hands/layout.py)."""

    pregrasp: np.ndarray
    grasp: np.ndarray
    squeeze: np.ndarray
    back_off: np.ndarray
    """Wrist retreat of the pregrasp [m], [B]."""
    penetration: np.ndarray
    """Deepest object sample inside the hand at the pregrasp [m], [B] (≤ PREGRASP_TOLERANCE unless none was free)."""


def six_axis_config(config: str | Path | None = None, overrides: list[str] | None = None):
    """The ``six_axis`` section of the validation config (:class:`~adfg_warp.validation.config.SixAxisConfig`):
    the defaults, then the user's ``config`` file, then ``overrides`` (``--set`` strings)."""
    from adfg_warp.config import load_stage_config
    from adfg_warp.validation.config import SixAxisConfig

    return SixAxisConfig.from_dict(load_stage_config("validation", config, overrides).get("six_axis"))


def approach_direction(spec: HandSpec) -> np.ndarray:
    """Unit approach direction in the root frame: from the grasp anchors on the root link to the start points of the
    GF axes on it (the palm normal of ``synthesis/init.py`` at any posture, since both sets ride on the root)."""
    palm = [p.xyz for p in spec.anchor_grasp if p.link == spec.root]
    centre = [g.start.xyz for f in spec.functional for g in f.gf if g.start.link == spec.root]
    if not palm or not centre:
        raise HandSpecError(f"{spec.source}: the pregrasp needs grasp anchors and GF start points on the root link "
                            f"{spec.root!r} (its approach direction)")
    d = np.mean(centre, axis=0) - np.mean(palm, axis=0)
    return d / max(float(np.linalg.norm(d)), 1e-12)


def _flex(hand: HandArrays, q: np.ndarray, amount: float) -> np.ndarray:
    out = np.array(q, dtype=np.float64)
    layout.joints(out)[:] = uniform_targets(out, hand.flexion_dof, hand.joint_lower, hand.joint_upper, amount)
    return out


def _penetration(fk: TorchHandFK, geometry: HandGeometry, q: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Deepest point of ``points [B, N, 3]`` inside any hand primitive at ``q [B, 9 + dof]`` [m], [B]."""
    with torch.no_grad():
        pos, rot = fk(torch.as_tensor(q, dtype=torch.float64))
    B, L = pos.shape[:2]
    quat = matrix_to_quat(rot.numpy().reshape(-1, 3, 3)).reshape(B, L, 4)
    X = np.concatenate([pos.numpy(), quat], axis=2).astype(np.float32)
    sdf = primitive_sdf(geometry, wp.array(X, dtype=wp.transform, device="cpu"),
                        wp.array(points.astype(np.float32), dtype=wp.vec3, device="cpu"))
    return np.maximum(0.0, -sdf.min(axis=(1, 2)))


def grasp_poses(spec: HandSpec, q: np.ndarray, object_points: list[np.ndarray], *,
                objects: list | None = None, cfg=None) -> GraspPoses:
    """Pregrasp, grasp and squeeze of grasps ``q [B, 9 + dof]``; ``object_points[b]`` are grasp ``b``'s object
    surface samples [N, 3] in the frame of ``q`` (at its scale, see :func:`object_samples`).
    ``objects[b]``: grasp ``b``'s :class:`~adfg_warp.validation.squeeze.SqueezeObject` (``squeeze_object`` of its
    mesh at its scale), needed by the ``balanced`` and ``contact`` squeezes. ``cfg``: the
    :class:`~adfg_warp.validation.config.SixAxisConfig` whose squeeze is used (default: :func:`six_axis_config`)."""
    q = np.asarray(q, dtype=np.float64).reshape(-1, layout.q_width(spec.dof_count))
    hand = hand_arrays_from_spec(spec)
    cfg = six_axis_config() if cfg is None else cfg
    squeeze = q.copy()
    layout.joints(squeeze)[:] = squeeze_targets(spec, q.astype(np.float32), objects,
                                                None if objects is None else np.arange(len(q)), cfg)
    opened = _flex(hand, q, -PREGRASP_OPEN)
    B = len(q)
    if B == 0:
        empty = np.zeros(0)
        return GraspPoses(opened, q, squeeze, empty, empty)
    direction = layout.rot6d_to_matrix(layout.rotation6d(q)) @ approach_direction(spec)
    geometry = HandGeometry.from_arrays(
        link_count=hand.link_count, prim_link=hand.prim_link, prim_type=hand.prim_type, prim_X_link=hand.prim_X_link,
        prim_size=hand.prim_size, prim_pair=np.zeros((0, 2)), surface_link=[], anchor_func_offsets=[0, 0],
        anchor_grasp_count=0, contact_count=0, device="cpu")
    fk = TorchHandFK.from_spec(spec, point_count=1, dtype=torch.float64)
    points = np.stack([np.asarray(p, np.float64) for p in object_points])
    K = len(BACK_OFFS)
    trial = np.repeat(opened[:, None, :], K, axis=1)
    trial[..., layout.TRANSLATION] -= np.asarray(BACK_OFFS)[None, :, None] * direction[:, None, :]
    depth = _penetration(fk, geometry, trial.reshape(B * K, -1), np.repeat(points, K, axis=0)).reshape(B, K)
    free = depth <= PREGRASP_TOLERANCE
    pick = np.where(free.any(axis=1), free.argmax(axis=1), K - 1)
    rows = np.arange(B)
    return GraspPoses(trial[rows, pick], q, squeeze, np.asarray(BACK_OFFS)[pick], depth[rows, pick])


def object_samples(vertices: np.ndarray, faces: np.ndarray, scale_factor: float, *,
                   count: int = OBJECT_SAMPLES) -> np.ndarray:
    """``count`` area-weighted surface samples of a stored (canonical) mesh at ``scale_factor`` [m], [count, 3];
    deterministic (the points of :func:`~adfg_warp.validation.squeeze.squeeze_object`)."""
    return squeeze_object(vertices, faces, scale_factor, count=count).points
