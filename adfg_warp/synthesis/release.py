"""The release step of synthesis (issue 15; config section ``release``, off by default): after Adam, the hand is
taken out of the object until no collision primitive is deeper than ``release.target``.

Penetration is measured as the contact squeeze measures contact (``validation/squeeze.py: find_contacts``): per
hand collision primitive, the smallest primitive SDF over the object's surface samples (``release.points``
area-weighted samples, of which each grasp keeps those within ``release.near`` of a primitive at its optimized
pose; ``kernels/primitives.py: prim_sdf_points_kernel``); its depth is ``max(−sdf, 0)``. Three moves,
each searched over a fixed grid of trial poses (batched: one SDF launch per chunk of trial poses) and interpolated
linearly between the last trial deeper than the target and the first one within it (the hand stops where it just
touches):

1. **Wrist**, where a primitive that no inward-flexion joint moves (the palm; the Shadow's little-finger
   metacarpal) is deeper than the target: the whole hand backs off along the outward object normal at the deepest
   such contact (the sample deepest inside the deepest of those primitives), in steps of ``release.back_step`` up
   to ``release.back_max``, until those primitives are within the target.
2. **Fingers**, from the pose after 1: per finger (the links below one moved link whose parent no joint moves,
   ``squeeze.finger_of_link``) whose flexion-moved primitives are deeper than the target, its inward-flexion
   joints open together (flexion angle minus the opening, clamped to the joint limits) in steps of
   ``squeeze.CLOSE_STEP`` up to ``release.open_max`` until those primitives are within the target.
3. **Wrist again**, where any primitive is still deeper than the target by more than :data:`SLACK` (opening does
   not clear a finger's side or back): as 1, over every primitive.

No trial moves a primitive farther than ``release.near`` from where it started (:func:`reach`; a search stops at
the first trial that would), so no sample the culling dropped can be reached. A move that never reaches the target
takes the trial of least depth (the first of equals; no move when the pose
itself is the least deep). A grasp (a finger) already within the target is not touched: its ``q`` (its joints)
stay bit-identical. Deterministic (no atomics; fixed samples per object: seed 0, independent of the batch).
Everything is in the object's canonical frame at its scale (the frame of ``q``).
"""

from __future__ import annotations

import numpy as np
import torch
import warp as wp

from adfg_warp.hands import layout
from adfg_warp.hands.fk import link_transforms
from adfg_warp.hands.torch_fk import TorchHandFK
from adfg_warp.kernels.enums import PrimType
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.objects.model import sample_surface
from adfg_warp.rotations import quat_to_matrix
from adfg_warp.usd.hand_arrays import hand_arrays_from_spec
from adfg_warp.validation import squeeze

SECTION = "release"
"""The synthesis config section of the release step."""
SLACK = 1.0e-4
"""Depth above the target [m] that move 3 leaves alone: what the interpolation of moves 1 and 2 between trials may
leave (a finger opened to "just within" the target can sit a few µm over it)."""


def release_enabled(config: dict) -> bool:
    """Whether the synthesis config turns the release step on (``release.enabled``)."""
    return bool(config.get(SECTION, {}).get("enabled", False))


def object_samples(assets: list[ObjectAsset], count: int) -> tuple[np.ndarray, np.ndarray]:
    """Per asset, ``count`` area-weighted surface samples and their outward normals: ``([O, count, 3], [O, count,
    3])`` [m]; seed 0 for every asset, so an object's samples do not depend on the batch it is in."""
    pts, nrm = [], []
    for asset in assets:
        p, n, _ = sample_surface(np.asarray(asset.vertices, np.float64), np.asarray(asset.faces, np.int64),
                                 np.zeros(len(asset.faces), np.int32), int(count), seed=0)
        pts.append(p)
        nrm.append(n)
    return np.stack(pts).astype(np.float32), np.stack(nrm).astype(np.float32)


def primitive_depths(model, q: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per pose and collision primitive, the depth ``max(−sdf, 0)`` [m] of the deepest object sample inside it and
    that sample's index: ``([P, C] float64, [P, C] int)`` for poses ``q [P, 9 + dof]`` and their object samples
    ``points [P, N, 3]``; poses in chunks that bound the ``[poses, N, C]`` SDF buffer as the squeeze does."""
    rows = max(1, squeeze.CHUNK * squeeze.SURFACE_SAMPLES // max(points.shape[1], 1))
    depth, index = [], []
    for start in range(0, len(q), rows):
        i, sdf = squeeze.find_contacts(model, q[start:start + rows], points[start:start + rows])
        depth.append(np.maximum(-sdf.cpu().numpy().astype(np.float64), 0.0))
        index.append(i.cpu().numpy())
    C = model.prim_link.shape[0]
    if not depth:
        return np.zeros((0, C)), np.zeros((0, C), np.int64)
    return np.concatenate(depth), np.concatenate(index)


def first_within(depth: np.ndarray, grid: np.ndarray, target: float) -> np.ndarray:
    """Per row of ``depth [R, K]`` (the depth at each move ``grid [K]``, ``grid[0] = 0``): the move at which the
    depth first falls to ``target`` or below, linear between the trials around it; where it never does, the trial
    of least depth (first of equals), [R]."""
    within = depth <= target
    k = np.where(within.any(axis=1), within.argmax(axis=1), -1)
    prev = np.clip(k - 1, 0, len(grid) - 1)
    d0 = np.take_along_axis(depth, prev[:, None], 1)[:, 0]
    d1 = np.take_along_axis(depth, np.clip(k, 0, None)[:, None], 1)[:, 0]
    fraction = np.clip((d0 - target) / np.maximum(d0 - d1, 1e-12), 0.0, 1.0)
    crossing = grid[prev] + fraction * (grid[np.clip(k, 0, None)] - grid[prev])
    return np.where(k == 0, 0.0, np.where(k > 0, crossing, grid[depth.argmin(axis=1)]))


def reach(model, q: np.ndarray, trial: np.ndarray) -> np.ndarray:
    """Per row and trial, a bound [m] on how far any point of any collision primitive moves from pose ``q [R, 9 +
    dof]`` to ``trial [R, K, 9 + dof]``: ``|Δ centre| + 2 |Δ quaternion| · r`` (r its bounding radius; ``2 |Δ
    quaternion| = 4 sin(θ / 4)`` bounds ``2 sin(θ / 2)``, the most a unit arm moves when turned by θ), ``[R, K]``."""
    R, K, W = trial.shape
    link, Xp, size = model.prim_link.numpy(), model.prim_X_link.numpy(), model.prim_size.numpy()
    kind = model.prim_type.numpy()
    radius = np.where(kind == PrimType.BOX, np.linalg.norm(size, axis=1),
                      size[:, 0] + np.where(kind == PrimType.CAPSULE, size[:, 1], 0.0))

    def frames(qq):
        X = link_transforms(model, wp.array(np.asarray(qq, np.float32), dtype=float, device=model.device))
        X = X.numpy()[:, link].astype(np.float64)  # [P, C, 7]: position, quaternion (x, y, z, w)
        rot = quat_to_matrix(X[..., 3:].reshape(-1, 4)).reshape(*X.shape[:2], 3, 3)
        return X[..., :3] + np.einsum("pcij,cj->pci", rot, Xp[:, :3]), X[..., 3:]

    c0, r0 = frames(q)
    ct, rt = frames(trial.reshape(-1, W))
    ct, rt = ct.reshape(R, K, -1, 3), rt.reshape(R, K, -1, 4)
    sign = np.where((rt * r0[:, None]).sum(-1, keepdims=True) < 0.0, -1.0, 1.0)
    chord = 2.0 * np.linalg.norm(rt - sign * r0[:, None], axis=-1)  # 4 sin(θ / 4) ≥ 2 sin(θ / 2); 0 if unrotated
    move = np.linalg.norm(ct - c0[:, None], axis=-1) + chord * radius
    return move.max(axis=2)


def _valid(model, q, trial, near: float) -> np.ndarray:
    """Trials [R, K] whose primitives all stay within ``near`` of where they started, up to the first that does
    not: where no sample further than ``near`` from the hand (culled by :func:`near_samples`) can be reached."""
    return np.logical_and.accumulate(reach(model, q, trial) <= near, axis=1)


def _grid(limit: float, step: float) -> np.ndarray:
    """Trial moves 0, step, …, limit (the last one exactly ``limit``)."""
    count = int(np.ceil(float(limit) / float(step) - 1e-9))
    return np.linspace(0.0, float(limit), count + 1)


def near_samples(model, q: np.ndarray, points: np.ndarray, normals: np.ndarray, margin: float):
    """Per grasp, the object samples within ``margin`` [m] of a collision primitive at ``q [B, 9 + dof]``
    (``points`` / ``normals [B, N, 3]``: each grasp's object samples), padded to one count by repeating the first
    kept sample (a grasp with none gets one sample 1 km away): ``([B, M, 3], [B, M, 3])``."""
    rows = max(1, squeeze.CHUNK * squeeze.SURFACE_SAMPLES // max(points.shape[1], 1))
    near = np.concatenate([squeeze.find_contacts(model, q[s:s + rows], points[s:s + rows], per_point=True)[1]
                           .cpu().numpy() < margin for s in range(0, len(q), rows)])
    keep = [np.flatnonzero(n) for n in near]
    count = max(1, max(len(k) for k in keep))
    out_p = np.full((len(q), count, 3), 1.0e3, np.float32)
    out_n = np.zeros((len(q), count, 3), np.float32)
    for b, k in enumerate(keep):
        if len(k):
            k = np.concatenate([k, np.full(count - len(k), k[0])])
            out_p[b], out_n[b] = points[b][k], normals[b][k]
    return out_p, out_n


def release(model, spec, q: np.ndarray, points: np.ndarray, normals: np.ndarray, cfg: dict) -> np.ndarray:
    """The released grasps (module docstring), ``[B, 9 + dof]`` float32, from ``q [B, 9 + dof]``; ``model``: the
    :class:`~adfg_warp.hands.model.HandModel`, ``spec`` its spec; ``points`` / ``normals [B, N, 3]``: each grasp's
    object samples (:func:`object_samples`, :func:`near_samples`); ``cfg``: the ``release`` section."""
    target = float(cfg["target"])
    q = np.array(q, dtype=np.float32, copy=True)
    hand = hand_arrays_from_spec(spec)
    flex = np.asarray(hand.flexion_dof, np.float64)
    tfk = TorchHandFK(model, dtype=torch.float64)
    finger = squeeze.finger_of_link(tfk.link_parent, squeeze.driven_links(tfk))
    flexed = np.zeros(tfk.link_count, dtype=bool)  # an inward-flexion joint on the link's chain from the root
    for link in range(1, tfk.link_count):
        dof = tfk.link_dof[link]
        flexed[link] = flexed[tfk.link_parent[link]] or (dof >= 0 and flex[dof] != 0)
    prim = model.prim_link.numpy()
    _back_off(model, q, points, normals, ~flexed[prim], target, cfg)
    _open_fingers(model, hand, q, points, np.where(flexed[prim], finger[prim], -1), finger, target, cfg)
    _back_off(model, q, points, normals, np.ones(len(prim), dtype=bool), target, cfg, slack=SLACK)
    return q


def _back_off(model, q, points, normals, group, target, cfg, *, slack: float = 0.0) -> None:
    """Moves 1 and 3 (module docstring) of the primitives in ``group [C]`` of the grasps deeper than ``target +
    slack``, in place on ``q``."""
    depth, index = primitive_depths(model, q, points)
    depth = np.where(group[None, :], depth, 0.0)
    rows = np.flatnonzero(depth.max(axis=1) > target + slack)
    if len(rows) == 0:
        return
    deepest = depth[rows].argmax(axis=1)
    direction = normals[rows, index[rows, deepest]].astype(np.float64)  # outward, [R, 3]
    grid = _grid(cfg["back_max"], cfg["back_step"])
    trial = np.repeat(q[rows][:, None], len(grid), axis=1)  # [R, K, 9 + dof]
    base = layout.translation(q[rows]).astype(np.float64)
    layout.translation(trial)[:] = base[:, None] + grid[None, :, None] * direction[:, None]
    d, _ = primitive_depths(model, trial.reshape(-1, q.shape[1]), np.repeat(points[rows], len(grid), axis=0))
    d = np.where(_valid(model, q[rows], trial, float(cfg["near"])),
                 d[:, group].max(axis=1).reshape(len(rows), len(grid)), np.inf)
    move = first_within(d, grid, target)
    moved = move > 0
    layout.translation(q)[rows[moved]] = (base + move[:, None] * direction)[moved]


def _open_fingers(model, hand, q, points, prim_finger, finger, target, cfg) -> None:
    """Move 2 (module docstring), in place on ``q``; ``prim_finger [C]``: each primitive's finger, −1 for those no
    inward-flexion joint moves; ``finger``: ``squeeze.finger_of_link``."""
    flex = np.asarray(hand.flexion_dof, np.float64)
    fingers = np.unique(prim_finger[prim_finger >= 0])
    if len(fingers) == 0:
        return
    depth, _ = primitive_depths(model, q, points)
    finger_depth = np.stack([depth[:, prim_finger == f].max(axis=1) for f in fingers], axis=1)  # [B, F]
    rows = np.flatnonzero((finger_depth > target).any(axis=1))
    if len(rows) == 0:
        return
    grid = _grid(cfg["open_max"], squeeze.CLOSE_STEP)
    base = layout.joints(q[rows]).astype(np.float64)
    trial = np.repeat(q[rows][:, None], len(grid), axis=1)
    layout.joints(trial)[:] = np.clip(base[:, None] - grid[None, :, None] * flex, hand.joint_lower, hand.joint_upper)
    d, _ = primitive_depths(model, trial.reshape(-1, q.shape[1]), np.repeat(points[rows], len(grid), axis=0))
    d = np.where(_valid(model, q[rows], trial, float(cfg["near"]))[..., None], d.reshape(len(rows), len(grid), -1),
                 np.inf)
    dof_finger = squeeze.finger_of_dof(hand, finger)
    joints = layout.joints(q)
    for j, f in enumerate(fingers):
        deep = finger_depth[rows, j] > target
        if not deep.any():
            continue
        move = first_within(d[deep][:, :, prim_finger == f].max(axis=2), grid, target)
        sel, cols = rows[deep][move > 0], np.flatnonzero((dof_finger == f) & (flex != 0))
        opened = np.clip(base[deep][move > 0][:, cols] - move[move > 0, None] * flex[cols], hand.joint_lower[cols],
                         hand.joint_upper[cols])
        joints[np.ix_(sel, cols)] = opened


def release_batch(ctx, q: wp.array, object_index: np.ndarray) -> wp.array:
    """:func:`release` of a synthesis batch's optimized ``q`` (a device array) with the context's hand and objects
    and its config's ``release`` section; a new device array."""
    cfg = ctx.config[SECTION]
    q_np = q.numpy()
    points, normals = object_samples(ctx.assets, int(cfg["points"]))
    obj = np.asarray(object_index, np.int64)
    points, normals = near_samples(ctx.hand, q_np, points[obj], normals[obj], float(cfg["near"]))
    out = release(ctx.hand, ctx.spec, q_np, points, normals, cfg)
    return wp.array(out, dtype=float, device=ctx.device)
