"""Axis-alignment initialization of synthesis (ScaleADFG): the pre-grasp posture, the hand's GF/FA axes, the
alignment to each object's axes and the approach search to first contact."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import warp as wp

from adfg_warp.errors import ConfigError
from adfg_warp.hands.fk import HandFK
from adfg_warp.hands.layout import make_q
from adfg_warp.hands.model import HandModel
from adfg_warp.kernels import sdf as sdf_kernels
from adfg_warp.synthesis.align import align_rotation, axis_angle_matrix
from adfg_warp.synthesis.context import SynthContext


class InitialGrasps(NamedTuple):
    """The initialization of a batch of ``B`` grasps."""

    q0: np.ndarray
    """Start parameters ``[B, 9 + dof]`` (hands/layout.py)."""
    finger: np.ndarray
    """Functional finger of each grasp [B], int32."""
    option: np.ndarray
    """GF option (row of the hand's GF axes) of each grasp [B], int32."""


class HandAxes(NamedTuple):
    """The hand's initialization axes in the hand frame at one posture."""

    gf_start: np.ndarray
    """Start point of each GF option [G, 3] [m]."""
    gf_end: np.ndarray
    """End point of each GF option [G, 3] [m]."""
    fa_point: np.ndarray
    """FA point per functional finger [F, 3] [m]."""
    fa_normal: np.ndarray
    """FA direction per functional finger [F, 3] (unit)."""
    palm_normal: np.ndarray
    """Palm anchors → grasp centre [3] (unit)."""
    grasp_centre: np.ndarray
    """Mean of the GF start points on the root link [3] [m]."""


def pregrasp_joints(hand: HandModel, flex: float) -> np.ndarray:
    """Joint angles [dof] of the pre-grasp: 0 clamped to the limits, inward-flexion joints moved ``flex`` of the way
    from there towards their closing limit."""
    lower, upper = hand.joint_lower.numpy(), hand.joint_upper.numpy()
    sign = hand.dof_flex_sign.numpy()
    q = np.clip(0.0, lower, upper)
    target = np.where(sign > 0, upper, lower)
    return np.where(sign != 0, q + flex * (target - q), q).astype(np.float32)


def _hand_axes(ctx: SynthContext, joints: np.ndarray) -> HandAxes:
    """The hand's GF/FA axes, palm normal and grasp centre at ``joints`` (see :class:`HandAxes`)."""
    hand = ctx.hand
    q = make_q(np.zeros((1, 3)), np.eye(3)[None], joints[None])
    fk = HandFK(hand, 1, requires_grad=False)
    fk.forward(wp.array(q, dtype=float, device=ctx.device))
    start = fk.points("gf_start")[0].numpy()[0]
    end = fk.points("gf_end")[0].numpy()[0]
    fa_p, fa_n = (a.numpy()[0] for a in fk.points("fa"))
    grasp = fk.points("anchor_grasp")[0].numpy()[0]
    root = hand.anchor_grasp_link.numpy() == 0
    palm = grasp[root].mean(axis=0) if root.any() else grasp.mean(axis=0)
    on_root = hand.gf_start_link.numpy() == 0
    centre = start[on_root].mean(axis=0) if on_root.any() else grasp.mean(axis=0)
    normal = centre - palm
    normal /= max(np.linalg.norm(normal), 1e-9)
    return HandAxes(start, end, fa_p, fa_n, normal, centre)


def _finger_index(ctx: SynthContext, name) -> int:
    """Index of the functional finger ``name`` of the hand (``init.fa_first`` entries), or a ConfigError."""
    fingers = list(ctx.hand.functional_fingers)
    if name not in fingers:
        raise ConfigError(f"synth config init.fa_first: {name!r} is not a functional finger of this hand; "
                          f"its functional fingers: {fingers}")
    return fingers.index(name)


def initialize(ctx: SynthContext, object_index: np.ndarray, grasp_index: np.ndarray, seed: int) -> InitialGrasps:
    """Axis-alignment initialization (ScaleADFG) of ``B`` grasps.

    Per grasp: the category's functional finger; a GF option of that finger (cycled by ``grasp_index``, so a thumb
    with three options uses all three); R aligning the hand GF exactly with the object GF (tilted by a small random
    jitter) and the hand FA with the object FA in the plane orthogonal to GF (the other way round for the functional
    fingers in ``init.fa_first``); the hand's grasp centre on the grasping part's centroid; then the approach
    search: the hand retreats along its palm normal to the nearest candidate distance whose grid-SDF penetration
    is within ``init.contact_margin`` ("first contact").

    When GF and FA are nearly parallel (a drill's trigger is pulled back towards the handle) the roll about GF is
    ill-defined, so ``init.roll_candidates`` rolls about GF are searched too (the FA-aligned roll first) and the one
    whose first contact is nearest the grasping part wins, then jittered by ``init.jitter_rotation``. The
    candidates of all grasps are scored by one max-depth kernel over rigidly placed hand points
    (``_approach_depths``).
    """
    ic = ctx.config["init"]
    rng = np.random.default_rng(seed)
    B = len(object_index)
    joints = pregrasp_joints(ctx.hand, float(ic["flex"]))
    # The hand axes come from a closed (grasping) posture: with the fingers curled, GF (grasp centre → functional
    # pad) points across the palm as in a real power grasp; from an open hand it would point along the fingers.
    axes = _hand_axes(ctx, pregrasp_joints(ctx.hand, float(ic["axes_flex"])))
    gf_finger = ctx.hand.gf_finger.numpy()
    finger = ctx.object_finger[object_index]
    option = np.empty(B, np.int32)
    for f in np.unique(finger):
        choices = np.flatnonzero(gf_finger == f)
        sel = finger == f
        option[sel] = choices[grasp_index[sel] % len(choices)]
    gf_h = axes.gf_end[option] - axes.gf_start[option]
    fa_h = axes.fa_normal[finger]
    gf_o = ctx.object_gf[object_index].copy()
    fa_o = ctx.object_fa[object_index]
    tilt = axis_angle_matrix(rng.normal(size=(B, 3)), rng.uniform(-1, 1, B) * float(ic["jitter_tilt"]))
    gf_o = np.einsum("bij,bj->bi", tilt, gf_o)
    # init.fa_first: these functional fingers' grasps align FA exactly and GF within the plane orthogonal to it. The
    # roll search and the spin below still turn about GF, so FA is exact for the first roll and before the spin only:
    # turning them about FA instead accepted 33 instead of 41 of 150 LEAP grasps (seed 5, docs/hands.md).
    fa_first = np.isin(finger, [_finger_index(ctx, name) for name in ic["fa_first"]])
    aligned = np.where(fa_first[:, None, None], align_rotation(fa_h, gf_h, fa_o, gf_o),
                       align_rotation(gf_h, fa_h, gf_o, fa_o))
    rolls = int(ic["roll_candidates"])
    steps = int(ic["retreat_steps"])
    distances = np.linspace(0.0, float(ic["retreat_max"]), steps)
    roll = np.arange(rolls) * (2.0 * np.pi / rolls)
    # Candidate rotations [B, R] and translations [B, R, S].
    rot = axis_angle_matrix(np.repeat(gf_o, rolls, axis=0), np.tile(roll, B)).reshape(B, rolls, 3, 3) @ aligned[:, None]
    t0 = ctx.object_grasp_centre[object_index][:, None] - np.einsum("brij,j->bri", rot, axes.grasp_centre)
    n_world = np.einsum("brij,j->bri", rot, axes.palm_normal)
    depth = _approach_depths(ctx, joints, rot.reshape(B * rolls, 3, 3), t0.reshape(B * rolls, 3),
                             -n_world.reshape(B * rolls, 3), distances, np.repeat(object_index, rolls))
    depth = depth.reshape(B, rolls, steps)
    ok = depth <= float(ic["contact_margin"])
    # First contact per roll: nearest free distance (the least penetrating one when none is free); then the roll
    # with the nearest first contact (ties: the FA-aligned roll, index 0, wins by argmin's first-index rule).
    pick = np.where(ok.any(axis=2), ok.argmax(axis=2), depth.argmin(axis=2))
    score = distances[pick] + np.where(ok.any(axis=2), 0.0, 1.0 + depth.min(axis=2))
    best = score.argmin(axis=1)
    b = np.arange(B)
    spin = axis_angle_matrix(gf_o, rng.uniform(-1, 1, B) * float(ic["jitter_rotation"]))
    rot_best = spin @ rot[b, best]
    t = (t0[b, best] - distances[pick[b, best], None] * n_world[b, best]
         + rng.uniform(-1, 1, (B, 3)) * float(ic["jitter_translation"]))
    # The spin turns about the GF axis through the grasp-part centroid, so the hand keeps its place on the part.
    pivot = ctx.object_grasp_centre[object_index]
    t = pivot + np.einsum("bij,bj->bi", spin, t - pivot)
    q0 = make_q(t, rot_best, np.repeat(joints[None], B, axis=0))
    return InitialGrasps(q0, finger.astype(np.int32), option)


def _approach_depths(ctx: SynthContext, joints: np.ndarray, rot: np.ndarray, origin: np.ndarray, direction: np.ndarray,
                     distances: np.ndarray, cand_object: np.ndarray) -> np.ndarray:
    """Max grid-SDF penetration depth [m] of the hand at ``joints`` placed at ``rot [C, 3, 3]``, ``origin + d ·
    direction [C, 3]`` for every ``d`` in ``distances [S]``: host ``[C, S]``.

    The pre-grasp posture is the same for every candidate, so the hand's surface points (every
    ``init.search_point_stride``-th) are placed once in the hand frame and the candidates differ only by a rigid
    transform (``kernels/sdf.py: rigid_candidates_max_depth_kernel``): no per-candidate FK and no point buffer.
    Launched in chunks of ``init.search_chunk`` (candidate × distance) rows.
    """
    ic = ctx.config["init"]
    o, d = ctx.objects, ctx.device
    stride = max(1, int(ic["search_point_stride"]))
    fk = HandFK(ctx.hand, 1, requires_grad=False)
    fk.forward(wp.array(make_q(np.zeros((1, 3)), np.eye(3)[None], joints[None]), dtype=float, device=d))
    local = wp.array(fk.points("surface")[0].numpy()[0][::stride], dtype=wp.vec3, device=d)
    dist = wp.array(np.asarray(distances, np.float32), dtype=float, device=d)
    C, S = len(rot), len(distances)
    out = np.empty((C, S), np.float32)
    chunk = max(1, int(ic["search_chunk"]) // max(S, 1))
    for start in range(0, C, chunk):
        stop = min(start + chunk, C)
        depth = wp.zeros((stop - start, S), dtype=float, device=d)
        wp.launch(sdf_kernels.rigid_candidates_max_depth_kernel, dim=(stop - start, local.shape[0]),
                  inputs=[o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res, local, dist,
                          wp.array(cand_object[start:stop].astype(np.int32), dtype=wp.int32, device=d),
                          wp.array(rot[start:stop].astype(np.float32), dtype=wp.mat33, device=d),
                          wp.array(origin[start:stop].astype(np.float32), dtype=wp.vec3, device=d),
                          wp.array(direction[start:stop].astype(np.float32), dtype=wp.vec3, device=d)],
                  outputs=[depth], device=d)
        out[start:stop] = depth.numpy()
    return out
