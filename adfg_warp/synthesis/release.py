"""The release step of synthesis (issue 15; config section ``release``, off by default): after Adam, the hand is
taken out of the object until no collision primitive is deeper than ``release.target``.

Penetration is measured as the contact squeeze measures contact (``validation/squeeze.py: find_contacts``): per
hand collision primitive, the smallest primitive SDF over ``release.points`` area-weighted object surface samples
(``kernels/primitives.py: prim_sdf_points_kernel``); its depth is ``max(−sdf, 0)``. Two moves, both searched over
a fixed grid of trial poses (batched: one SDF launch per chunk of trial poses) and interpolated linearly between the
last trial deeper than the target and the first one within it (the hand stops where it just touches):

1. **Wrist**, where a primitive of a link no joint moves (the palm) is deeper than the target: the whole hand
   backs off along the outward object normal at the deepest palm contact (the sample deepest inside the deepest
   palm primitive), in steps of ``release.back_step`` up to ``release.back_max``, until the palm is within the
   target.
2. **Fingers**, from the pose after 1: per finger (the links below one moved link whose parent no joint moves,
   ``squeeze.finger_of_link``) deeper than the target, its inward-flexion joints open together (flexion angle
   minus the opening, clamped to the joint limits) in steps of ``squeeze.CLOSE_STEP`` up to ``release.open_max``
   until its deepest primitive is within the target.

A move that never reaches the target takes the trial of least depth (the first of equals; no move when the pose
itself is the least deep). A grasp (a finger) already within the target is not touched: its ``q`` (its joints)
stay bit-identical. Deterministic (no atomics; fixed samples per object: seed 0, independent of the batch).
Everything is in the object's canonical frame at its scale (the frame of ``q``).
"""

from __future__ import annotations

import numpy as np
import torch
import warp as wp

from adfg_warp.hands import layout
from adfg_warp.hands.torch_fk import TorchHandFK
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.objects.model import sample_surface
from adfg_warp.usd.hand_arrays import hand_arrays_from_spec
from adfg_warp.validation import squeeze

SECTION = "release"
"""The synthesis config section of the release step."""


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


def _grid(limit: float, step: float) -> np.ndarray:
    """Trial moves 0, step, …, limit (the last one exactly ``limit``)."""
    count = int(np.ceil(float(limit) / float(step) - 1e-9))
    return np.linspace(0.0, float(limit), count + 1)


def release(model, spec, q: np.ndarray, grasp_object: np.ndarray, points: np.ndarray, normals: np.ndarray,
            cfg: dict) -> np.ndarray:
    """The released grasps (module docstring), ``[B, 9 + dof]`` float32, from ``q [B, 9 + dof]``; ``model``: the
    :class:`~adfg_warp.hands.model.HandModel`, ``spec`` its spec; ``points`` / ``normals [O, N, 3]``:
    :func:`object_samples`, ``grasp_object [B]`` each grasp's row of them; ``cfg``: the ``release`` section."""
    target = float(cfg["target"])
    q = np.array(q, dtype=np.float32, copy=True)
    grasp_object = np.asarray(grasp_object, np.int64)
    tfk = TorchHandFK(model, dtype=torch.float64)
    finger = squeeze.finger_of_link(tfk.link_parent, squeeze.driven_links(tfk))
    prim_finger = finger[model.prim_link.numpy()]
    depth, index = primitive_depths(model, q, points[grasp_object])
    palm = prim_finger < 0
    if palm.any():
        _back_off(model, q, grasp_object, points, normals, depth, index, palm, target, cfg)
    _open_fingers(model, spec, q, grasp_object, points, finger, target, cfg)
    return q


def _back_off(model, q, grasp_object, points, normals, depth, index, palm, target, cfg) -> None:
    """Move 1 (module docstring), in place on ``q``."""
    palm_depth = np.where(palm[None, :], depth, 0.0)
    rows = np.flatnonzero(palm_depth.max(axis=1) > target)
    if len(rows) == 0:
        return
    deepest = palm_depth[rows].argmax(axis=1)
    direction = normals[grasp_object[rows], index[rows, deepest]].astype(np.float64)  # outward, [R, 3]
    grid = _grid(cfg["back_max"], cfg["back_step"])
    trial = np.repeat(q[rows][:, None], len(grid), axis=1)  # [R, K, 9 + dof]
    base = layout.translation(q[rows]).astype(np.float64)
    layout.translation(trial)[:] = base[:, None] + grid[None, :, None] * direction[:, None]
    per_pose = np.repeat(grasp_object[rows], len(grid))
    d, _ = primitive_depths(model, trial.reshape(-1, q.shape[1]), points[per_pose])
    move = first_within(d[:, palm].max(axis=1).reshape(len(rows), len(grid)), grid, target)
    moved = move > 0
    layout.translation(q)[rows[moved]] = (base + move[:, None] * direction)[moved]


def _open_fingers(model, spec, q, grasp_object, points, finger, target, cfg) -> None:
    """Move 2 (module docstring), in place on ``q``; ``finger``: ``squeeze.finger_of_link``."""
    hand = hand_arrays_from_spec(spec)
    prim_finger = finger[model.prim_link.numpy()]
    flex = np.asarray(hand.flexion_dof, np.float64)
    fingers = np.unique(prim_finger[prim_finger >= 0])
    depth, _ = primitive_depths(model, q, points[grasp_object])
    finger_depth = np.stack([depth[:, prim_finger == f].max(axis=1) for f in fingers], axis=1)  # [B, F]
    rows = np.flatnonzero((finger_depth > target).any(axis=1))
    if len(rows) == 0:
        return
    grid = _grid(cfg["open_max"], squeeze.CLOSE_STEP)
    base = layout.joints(q[rows]).astype(np.float64)
    trial = np.repeat(q[rows][:, None], len(grid), axis=1)
    layout.joints(trial)[:] = np.clip(base[:, None] - grid[None, :, None] * flex, hand.joint_lower, hand.joint_upper)
    per_pose = np.repeat(grasp_object[rows], len(grid))
    d, _ = primitive_depths(model, trial.reshape(-1, q.shape[1]), points[per_pose])
    d = d.reshape(len(rows), len(grid), -1)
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
    points, normals = object_samples(ctx.assets, int(cfg["points"]))
    out = release(ctx.hand, ctx.spec, q.numpy(), object_index, points, normals, cfg)
    return wp.array(out, dtype=float, device=ctx.device)
