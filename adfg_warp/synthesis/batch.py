"""Batched grasp synthesis on one device: axis-alignment initialization, Adam on the Warp energy, metrics, filters.

Data flow of one batch (all grasps at once, every grasp with its own object entry)::

    q0 = initialize(...)                     axis alignment + approach search (grid SDF) + jitter     (init.py)
    for step in range(steps):                FK → HandBatch → GraspEnergy (tape) → grads → Adam   (optimize.py)
    q = release(q)                           option release.enabled (off): hand out of the object  (release.py)
    metrics = GraspEnergy.metrics(batch)     d_F, d_G, d_IP (collision primitives, exact SDF), d_SP
    filter → records                         dict of per-grasp arrays (the dataset's /grasps fields)
"""

from __future__ import annotations

import numpy as np

from adfg_warp.dataset.store import REJECT_REASONS
from adfg_warp.energy import TERM_NAMES
from adfg_warp.hands.fk import HandFK
from adfg_warp.hands.layout import joints, rot6d_to_matrix, rotation6d, translation
from adfg_warp.hands.model import HandModel
from adfg_warp.rotations import matrix_to_quat
from adfg_warp.synthesis.context import SynthContext
from adfg_warp.synthesis.init import InitialGrasps, initialize
from adfg_warp.synthesis.optimize import OptimizeResult, hand_batch, optimize
from adfg_warp.synthesis.release import release_batch, release_enabled
from adfg_warp.timing import StageTimes, stage_of

LOSS_TERMS = TERM_NAMES
"""Order of the ``loss_terms`` columns stored per grasp."""


def synthesize_batch(ctx: SynthContext, object_index: np.ndarray, grasp_index: np.ndarray, seed: int, *,
                     times: StageTimes | None = None) -> dict:
    """Initialize, optimize, measure and filter one batch; returns per-grasp records (``/grasps`` fields).

    ``times`` (optional) accumulates the seconds of the ``init``, ``optimize``, ``release`` (when on) and
    ``metrics`` stages."""
    stage = stage_of(times)
    object_index = np.asarray(object_index, np.int32)
    with stage("init"):
        init = initialize(ctx, object_index, np.asarray(grasp_index), seed)
    with stage("optimize"):
        result = optimize(ctx, init.q0, object_index, init.finger, option=init.option)
    if release_enabled(ctx.config):
        with stage("release"):
            result = released(ctx, result, object_index)
    with stage("metrics"):
        return _records(ctx, init, result)


def released(ctx: SynthContext, result: OptimizeResult, object_index: np.ndarray) -> OptimizeResult:
    """``result`` with its ``q`` released (``synthesis/release.py``) and its batch (FK) at the released ``q``."""
    q = release_batch(ctx, result.q, object_index)
    fk = HandFK(ctx.hand, q.shape[0], requires_grad=False)
    fk.forward(q)
    b = result.batch
    patch = (b.patch_link, b.patch_weight) if b.patch_weight is not None else None
    return result._replace(q=q, batch=hand_batch(fk, b.grasp_object, b.grasp_finger, patch))


def _records(ctx: SynthContext, init: InitialGrasps, result: OptimizeResult) -> dict:
    """Final energy, metrics and filter bits at the optimized ``q`` → the per-grasp record arrays."""
    energy, batch = result.energy, result.batch
    energy.evaluate(batch, check=False)
    weighted = energy.energy.numpy().copy()  # before metrics(), which re-evaluates with unit weights
    metrics = energy.metrics(batch)
    q_np = result.q.numpy()
    B = len(q_np)
    d_f = metrics["d_F"][np.arange(B), init.finger]
    values = {"d_g": metrics["d_G"], "d_f": d_f, "d_ip": metrics["d_IP"], "d_sp": metrics["d_SP"]}
    finite = result.finite & np.isfinite(q_np).all(axis=1) & np.isfinite(weighted).all(axis=1)
    for v in values.values():
        finite &= np.isfinite(v)
    thresholds = ctx.config["filter"]
    mask = np.zeros(B, np.uint8)
    for bit, name in enumerate(REJECT_REASONS):
        if name == "non_finite":
            mask |= np.where(~finite, 1 << bit, 0).astype(np.uint8)
        else:
            mask |= np.where(~(values[name] <= float(thresholds[name])), 1 << bit, 0).astype(np.uint8)
    rot = rot6d_to_matrix(rotation6d(q_np).astype(np.float64))
    return {
        "q": q_np.astype(np.float32),
        "wrist_translation": translation(q_np).astype(np.float32),
        "wrist_quat": matrix_to_quat(rot).astype(np.float32),
        "joint_angles": all_joint_angles(ctx.hand, q_np),
        "init_option": init.option.astype(np.int16),
        "functional_finger": init.finger.astype(np.int16),
        **{k: np.asarray(v, np.float32) for k, v in values.items()},
        "d_ip_surface": np.asarray(metrics["d_IP_surface"], np.float32),
        "loss": weighted.sum(axis=1).astype(np.float32),
        "loss_terms": weighted.astype(np.float32),
        "steps": np.full(B, int(ctx.config["optimize"]["steps"]), np.int32),
        "accepted": mask == 0,
        "reject_mask": mask,
    }


def all_joint_angles(hand: HandModel, q: np.ndarray) -> np.ndarray:
    """Angles [B, joint_count] of every movable joint (coupled ones from their mimic rule), spec order."""
    spec = hand.spec
    dof = {n: i for i, n in enumerate(spec.dof_names)}
    angles = joints(q)
    out = []
    for joint in spec.joints:
        if not joint.movable:
            continue
        if joint.mimic is None:
            out.append(angles[:, dof[joint.name]])
        else:
            out.append(joint.mimic.scale * angles[:, dof[joint.mimic.joint]] + joint.mimic.offset)
    return np.stack(out, axis=1).astype(np.float32)
