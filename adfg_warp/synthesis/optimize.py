"""Batched grasp synthesis on one device: axis-alignment initialization, Adam on the Warp energy, metrics, filters.

Data flow of one batch (all grasps at once, every grasp with its own object entry)::

    q0 = initialize(...)                     axis alignment + approach search (grid SDF) + jitter
    for step in range(steps):                FK → HandBatch → GraspEnergy (tape) → per-grasp grads → Adam
    metrics = GraspEnergy.metrics(batch)     d_F, d_G, d_IP (exact), d_SP
    filter → records                         dict of per-grasp arrays (the dataset's /grasps fields)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from adfg_warp.dataset.store import REJECT_REASONS
from adfg_warp.errors import ConfigError
from adfg_warp.hands.fk import HandFK
from adfg_warp.hands.layout import JOINT_START, make_q, rot6d_to_matrix
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import HandSpec
from adfg_warp.losses import TERM_NAMES, HandGeometry
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.categories import load_category
from adfg_warp.objects.frame import face_areas_normals, part_axes
from adfg_warp.objects.model import ObjectModel
from adfg_warp.rotations import matrix_to_quat
from adfg_warp.synthesis.align import align_rotation, axis_angle_matrix
from adfg_warp.synthesis.solver import optimize
from adfg_warp.timing import StageTimes, stage_of

LOSS_TERMS = TERM_NAMES
"""Order of the ``loss_terms`` columns stored per grasp."""


@dataclass
class SynthContext:
    """Static data of one synthesis batch: hand, objects on the device, per-object axes and functional finger."""

    hand: HandModel
    spec: HandSpec
    geometry: HandGeometry
    objects: ObjectModel
    assets: list[ObjectAsset]
    config: dict
    device: str
    object_gf: np.ndarray
    """Object GF axes [O, 3] (grasping-part centroid → functional-part centroid, unit)."""
    object_fa: np.ndarray
    """Object FA axes [O, 3] (mean inward normal of the functional part, unit)."""
    object_func_centre: np.ndarray
    """Functional-part centroids [O, 3] [m]."""
    object_grasp_centre: np.ndarray
    """Grasping-part centroids [O, 3] [m]."""
    object_finger: np.ndarray
    """Functional finger index (into ``hand.functional_fingers``) per object [O]."""

    @classmethod
    def build(cls, hand: HandModel, spec: HandSpec, assets: list[ObjectAsset], config: dict, device: str, *,
              bases: list | None = None):
        """Build the device data; ``bases`` (optional, per asset) are the assets' ObjectBase (see ObjectModel)."""
        oc = config["objects"]
        objects = ObjectModel.build(assets, device, point_count=int(oc["point_count"]), sdf_res=int(oc["sdf_res"]),
                                    affordance_point_count=int(oc["affordance_points"]), bases=bases)
        gf, fa, centre, gcentre, finger = [], [], [], [], []
        for o, asset in enumerate(assets):
            base = bases[o] if bases is not None else None
            if base is not None and base.axes is not None:
                factor = float(asset.meta.get("scale_factor", 1.0))
                g, f, c_func, c_grasp = base.axes
                c_func, c_grasp = c_func * factor, c_grasp * factor
            else:
                g, f = part_axes(asset)
                areas, _, centroids = face_areas_normals(asset.vertices, asset.faces)
                func = asset.face_labels == PartLabel.FUNCTIONAL
                grasp = asset.face_labels == PartLabel.GRASP
                c_func = np.average(centroids[func], axis=0, weights=areas[func])
                c_grasp = np.average(centroids[grasp], axis=0, weights=areas[grasp])
            gf.append(g)
            fa.append(f)
            centre.append(c_func)
            gcentre.append(c_grasp)
            name = load_category(asset.category).functional_finger
            if name not in hand.functional_fingers:
                raise ConfigError(f"category {asset.category!r} wants functional finger {name!r}, which hand "
                                  f"{spec.name!r} does not define (it has {', '.join(hand.functional_fingers)})")
            finger.append(hand.functional_fingers.index(name))
        return cls(hand=hand, spec=spec, geometry=HandGeometry.from_hand_model(hand, device), objects=objects,
                   assets=assets, config=config, device=device, object_gf=np.array(gf), object_fa=np.array(fa),
                   object_func_centre=np.array(centre), object_grasp_centre=np.array(gcentre), object_finger=np.array(finger, np.int32))


def pregrasp_joints(hand: HandModel, flex: float) -> np.ndarray:
    """Joint angles [dof] of the pre-grasp: 0 clamped to the limits, inward-flexion joints moved ``flex`` of the way
    from there towards their closing limit."""
    lower, upper = hand.joint_lower.numpy(), hand.joint_upper.numpy()
    sign = hand.dof_flex_sign.numpy()
    q = np.clip(0.0, lower, upper)
    target = np.where(sign > 0, upper, lower)
    return np.where(sign != 0, q + flex * (target - q), q).astype(np.float32)


def _hand_axes(ctx: SynthContext, joints: np.ndarray):
    """Hand-frame GF start/end per GF option, FA point/direction per finger, the palm normal (palm anchors → grasp
    centre) and the grasp centre (the GF start points on the root link), at ``joints``."""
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
    return start, end, fa_p, fa_n, normal, centre


def initialize(ctx: SynthContext, object_index: np.ndarray, grasp_index: np.ndarray, seed: int) -> tuple:
    """Axis-alignment initialization (ScaleADFG): returns ``(q0 [B, 9+dof], finger [B], option [B])``.

    Per grasp: the category's functional finger; a GF option of that finger (cycled by ``grasp_index``, so a thumb
    with three options uses all three); R aligning the hand GF exactly with the object GF (tilted by a small random
    jitter) and the hand FA with the object FA in the plane orthogonal to GF; the hand's grasp centre on the
    grasping part's centroid; then the approach search: the hand retreats along its palm normal to the nearest
    candidate distance whose grid-SDF penetration is within ``init.contact_margin`` ("first contact").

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
    start, end, fa_p, fa_n, palm_normal, grasp_centre = _hand_axes(ctx, pregrasp_joints(ctx.hand, float(ic["axes_flex"])))
    gf_finger = ctx.hand.gf_finger.numpy()
    finger = ctx.object_finger[object_index]
    option = np.empty(B, np.int32)
    for f in np.unique(finger):
        choices = np.flatnonzero(gf_finger == f)
        sel = finger == f
        option[sel] = choices[grasp_index[sel] % len(choices)]
    gf_h = end[option] - start[option]
    fa_h = fa_n[finger]
    gf_o = ctx.object_gf[object_index].copy()
    fa_o = ctx.object_fa[object_index]
    tilt = axis_angle_matrix(rng.normal(size=(B, 3)), rng.uniform(-1, 1, B) * float(ic["jitter_tilt"]))
    gf_o = np.einsum("bij,bj->bi", tilt, gf_o)
    aligned = align_rotation(gf_h, fa_h, gf_o, fa_o)
    rolls = int(ic["roll_candidates"])
    steps = int(ic["retreat_steps"])
    distances = np.linspace(0.0, float(ic["retreat_max"]), steps)
    roll = np.arange(rolls) * (2.0 * np.pi / rolls)
    # Candidate rotations [B, R] and translations [B, R, S].
    rot = axis_angle_matrix(np.repeat(gf_o, rolls, axis=0), np.tile(roll, B)).reshape(B, rolls, 3, 3) @ aligned[:, None]
    t0 = ctx.object_grasp_centre[object_index][:, None] - np.einsum("brij,j->bri", rot, grasp_centre)
    n_world = np.einsum("brij,j->bri", rot, palm_normal)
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
    return q0, finger.astype(np.int32), option


def _approach_depths(ctx: SynthContext, joints: np.ndarray, rot: np.ndarray, origin: np.ndarray, direction: np.ndarray,
                     distances: np.ndarray, cand_object: np.ndarray) -> np.ndarray:
    """Max grid-SDF penetration depth [m] of the hand at ``joints`` placed at ``rot [C, 3, 3]``, ``origin + d ·
    direction [C, 3]`` for every ``d`` in ``distances [S]``: host ``[C, S]``.

    The pre-grasp posture is the same for every candidate, so the hand's surface points (every
    ``init.search_point_stride``-th) are placed once in the hand frame and the candidates differ only by a rigid
    transform (``kernels/sdf.py: rigid_candidates_max_depth_kernel``): no per-candidate FK and no point buffer.
    Launched in chunks of ``init.search_chunk`` (candidate × distance) rows.
    """
    from adfg_warp.kernels import sdf as sdf_kernels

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


def synthesize_batch(ctx: SynthContext, object_index: np.ndarray, grasp_index: np.ndarray, seed: int, *,
                     times: StageTimes | None = None) -> dict:
    """Initialize, optimize, measure and filter one batch; returns per-grasp records (``/grasps`` fields).

    ``times`` (optional) accumulates the seconds of the ``init``, ``optimize`` and ``metrics`` stages."""
    stage = stage_of(times)
    object_index = np.asarray(object_index, np.int32)
    with stage("init"):
        q0, finger, option = initialize(ctx, object_index, np.asarray(grasp_index), seed)
    with stage("optimize"):
        q, energy, batch, finite, fk = optimize(ctx, q0, object_index, finger)
    with stage("metrics"):
        return _records(ctx, object_index, q, energy, batch, finite, finger, option)


def _records(ctx, object_index, q, energy, batch, finite, finger, option) -> dict:
    """Final energy, metrics and filter bits at the optimized ``q`` → the per-grasp record arrays."""
    energy.evaluate(batch, check=False)
    weighted = energy.energy.numpy().copy()  # before metrics(), which re-evaluates with unit weights
    metrics = energy.metrics(batch)
    q_np = q.numpy()
    B = len(object_index)
    d_f = metrics["d_F"][np.arange(B), finger]
    values = {"d_g": metrics["d_G"], "d_f": d_f, "d_ip": metrics["d_IP"], "d_sp": metrics["d_SP"]}
    finite &= np.isfinite(q_np).all(axis=1) & np.isfinite(weighted).all(axis=1)
    for v in values.values():
        finite &= np.isfinite(v)
    thresholds = ctx.config["filter"]
    mask = np.zeros(B, np.uint8)
    for bit, name in enumerate(REJECT_REASONS):
        if name == "non_finite":
            mask |= np.where(~finite, 1 << bit, 0).astype(np.uint8)
        else:
            mask |= np.where(~(values[name] <= float(thresholds[name])), 1 << bit, 0).astype(np.uint8)
    rot = rot6d_to_matrix(q_np[:, 3:9].astype(np.float64))
    return {
        "q": q_np.astype(np.float32),
        "wrist_translation": q_np[:, 0:3].astype(np.float32),
        "wrist_quat": matrix_to_quat(rot).astype(np.float32),
        "joint_angles": all_joint_angles(ctx.hand, q_np),
        "init_option": option.astype(np.int16),
        "functional_finger": finger.astype(np.int16),
        **{k: np.asarray(v, np.float32) for k, v in values.items()},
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
    out = []
    for joint in spec.joints:
        if not joint.movable:
            continue
        if joint.mimic is None:
            out.append(q[:, JOINT_START + dof[joint.name]])
        else:
            out.append(joint.mimic.scale * q[:, JOINT_START + dof[joint.mimic.joint]] + joint.mimic.offset)
    return np.stack(out, axis=1).astype(np.float32)
