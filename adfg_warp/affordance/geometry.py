"""Batched torch geometry for affordance transfer: k-NN, PCA frames, hypothesis affine ICP, non-rigid refinement.

Everything works on ``[B, N, 3]`` float32 tensors on any torch device (CPU in tests, CUDA for volume).
"""

from __future__ import annotations

import itertools

import numpy as np
import torch


def knn(query: torch.Tensor, ref: torch.Tensor, k: int, *, chunk: int = 4096) -> tuple[torch.Tensor, torch.Tensor]:
    """k nearest neighbours of each query point among ``ref``.

    Args:
        query: [B, N, D]; ref: [B, M, D] (or [M, D], shared by the batch).
        k: neighbour count (<= M).
    Returns:
        (squared distances [B, N, k], indices [B, N, k] int64), nearest first.
    """
    if ref.dim() == 2:
        ref = ref.unsqueeze(0).expand(query.shape[0], -1, -1)
    dists, index = [], []
    for start in range(0, query.shape[1], chunk):
        d = torch.cdist(query[:, start:start + chunk], ref).square_()
        dv, di = torch.topk(d, k, dim=-1, largest=False, sorted=True)
        dists.append(dv)
        index.append(di)
    return torch.cat(dists, dim=1), torch.cat(index, dim=1)


def gather_points(values: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """``values[b, index[b, ...]]``: values [B, M, C], index [B, ...] → [B, ..., C]."""
    batch = values.shape[0]
    flat = index.reshape(batch, -1)
    out = torch.gather(values, 1, flat.unsqueeze(-1).expand(-1, -1, values.shape[-1]))
    return out.reshape(*index.shape, values.shape[-1])


def proper_signed_permutations() -> torch.Tensor:
    """The 24 rotation matrices that permute and flip coordinate axes (det = +1), shape [24, 3, 3]; identity first."""
    mats = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            m = np.zeros((3, 3))
            for row, (col, s) in enumerate(zip(perm, signs)):
                m[row, col] = s
            if np.linalg.det(m) > 0:
                mats.append(m)
    return torch.tensor(np.stack(mats), dtype=torch.float32)


def dense_hypotheses(tilt_deg: float = 30.0) -> torch.Tensor:
    """The 24 signed axis permutations, each also tilted by ±``tilt_deg`` about each axis: [168, 3, 3]
    (x' = x @ H); the 24 untilted ones first. Covers principal frames that rotate with a shape's proportions."""
    base = proper_signed_permutations().double()
    c, s = np.cos(np.deg2rad(tilt_deg)), np.sin(np.deg2rad(tilt_deg))
    tilts = [np.eye(3)]
    for axis in range(3):
        for sign in (1.0, -1.0):
            m = np.eye(3)
            i, j = [a for a in range(3) if a != axis]
            m[i, i], m[i, j], m[j, i], m[j, j] = c, -sign * s, sign * s, c
            tilts.append(m)
    tilt = torch.tensor(np.stack(tilts))
    return (tilt[:, None] @ base[None]).reshape(-1, 3, 3).float()


def spin_hypotheses(axis: int, step_deg: float) -> torch.Tensor:
    """The 24 signed axis permutations, each followed by spins about template ``axis`` in steps of ``step_deg``:
    [24 · round(360 / step_deg), 3, 3] (x' = x @ H). For templates that are (nearly) symmetric about ``axis``."""
    base = proper_signed_permutations().double()
    spins = []
    for angle in np.arange(0.0, 360.0 - 1e-6, step_deg):
        c, s = np.cos(np.deg2rad(angle)), np.sin(np.deg2rad(angle))
        m = np.eye(3)
        i, j = [a for a in range(3) if a != axis]
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        spins.append(m)
    spin = torch.tensor(np.stack(spins))
    return (base[:, None] @ spin[None]).reshape(-1, 3, 3).float()


def sign_flips() -> torch.Tensor:
    """The 4 proper sign flips of a principal frame (diag(±1, ±1, ±1), det = +1), shape [4, 3, 3]; identity first."""
    return torch.tensor(np.stack([np.diag(s) for s in ((1, 1, 1), (-1, -1, 1), (-1, 1, -1), (1, -1, -1))]),
                        dtype=torch.float32)


def pca_frame(points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Principal frame of point clouds [B, N, 3] (uniform surface samples ≈ area weighting).

    Returns (centroid [B, 3], axes [B, 3, 3]) with the axes as **columns**, by decreasing variance, each axis signed
    so that the third moment of the coordinates along it is positive (the first two; the third completes a
    right-handed frame). Local coordinates are ``(p - centroid) @ axes``.
    """
    centroid = points.mean(dim=1)
    centred = points - centroid[:, None]
    cov = centred.transpose(1, 2) @ centred / points.shape[1]
    _, vecs = torch.linalg.eigh(cov.double())
    axes = vecs.flip(-1).to(points.dtype)  # decreasing variance
    local = centred @ axes
    skew = (local ** 3).mean(dim=1)  # [B, 3]
    signs = torch.where(skew[:, :2] < 0, -1.0, 1.0).to(points.dtype)
    axes = torch.cat([axes[:, :, :2] * signs[:, None, :], torch.zeros_like(axes[:, :, 2:])], dim=2)
    axes[:, :, 2] = torch.linalg.cross(axes[:, :, 0], axes[:, :, 1])
    return centroid, axes


def chamfer(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Symmetric mean squared Chamfer distance between [B, N, 3] and [B, M, 3] (or [M, 3]), shape [B]."""
    if b.dim() == 2:
        b = b.unsqueeze(0).expand(a.shape[0], -1, -1)
    d = torch.cdist(a, b).square_()
    return d.min(dim=2).values.mean(dim=1) + d.min(dim=1).values.mean(dim=1)


def _homogeneous(points: torch.Tensor) -> torch.Tensor:
    return torch.cat([points, torch.ones_like(points[..., :1])], dim=-1)


def affine_icp(source: torch.Tensor, target: torch.Tensor, init: torch.Tensor, *, iterations: int,
               ridge: float, source_normals: torch.Tensor | None = None,
               target_normals: torch.Tensor | None = None, normal_weight: float = 0.0,
               init_ridge: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Affine ICP with symmetric (source→target and target→source) correspondences, batched over hypotheses.

    Minimises ``Σ ||[p 1] W - y||²`` over the correspondences plus ``ridge · n · ||W_lin - init_lin||²`` (keeps the
    map close to the initial rotation-and-scale, so it cannot collapse or shear without evidence).

    Args:
        source: [B, N, 3] points to move; target: [M, 3] fixed points (shared).
        init: [B, 4, 3] initial affine map (``x' = [x 1] @ W``).
        init_ridge: [B, 4, 3] map the ridge pulls toward (default ``init``; set when resuming a coarse run).
        iterations: ICP rounds; ridge: regulariser weight (dimensionless).
        source_normals/target_normals: optional unit normals [B, N, 3] / [M, 3] for normal-aware matching, weight
            ``normal_weight`` [m²] per unit of squared normal difference.
    Returns:
        (W [B, 4, 3], final symmetric Chamfer distance [B] in target units²).
    """
    batch, count, _ = source.shape
    ph = _homogeneous(source)  # [B, N, 4]
    tgt = target.unsqueeze(0).expand(batch, -1, -1)
    use_normals = normal_weight > 0.0 and source_normals is not None and target_normals is not None
    if use_normals:
        tgt_n = target_normals.unsqueeze(0).expand(batch, -1, -1)
    weights = init.clone()
    anchor = init if init_ridge is None else init_ridge
    eye = torch.zeros(4, 4, dtype=source.dtype, device=source.device)
    eye[:3, :3] = torch.eye(3, dtype=source.dtype, device=source.device)
    lam = ridge * (count + target.shape[0])
    for _ in range(iterations):
        moved = ph @ weights
        d = torch.cdist(moved, tgt).square_()
        if use_normals:
            lin = weights[:, :3, :]
            nrm = torch.nn.functional.normalize(source_normals @ torch.linalg.inv(lin.transpose(1, 2)), dim=-1)
            d = d + normal_weight * (2.0 - 2.0 * nrm @ tgt_n.transpose(1, 2))
        nn_st = d.argmin(dim=2)  # [B, N]  source → target
        nn_ts = d.transpose(1, 2).contiguous().argmin(dim=2)  # [B, M]  target → source
        a = torch.cat([ph, gather_points(ph, nn_ts)], dim=1)  # [B, N+M, 4]
        y = torch.cat([gather_points(tgt, nn_st), tgt], dim=1)
        ata = a.transpose(1, 2) @ a + lam * eye
        aty = a.transpose(1, 2) @ y + lam * (eye @ anchor)
        weights = torch.linalg.solve(ata, aty)
    return weights, chamfer(ph @ weights, target)


def smooth_field(field: torch.Tensor, neighbours: torch.Tensor, rounds: int) -> torch.Tensor:
    """Average a per-point field [B, N, C] over each point's neighbours [B, N, k] ``rounds`` times."""
    for _ in range(rounds):
        field = gather_points(field, neighbours).mean(dim=2)
    return field


def nonrigid_refine(points: torch.Tensor, target: torch.Tensor, neighbours: torch.Tensor, *, iterations: int,
                    smooth_rounds: int, step: float) -> torch.Tensor:
    """Coherent drift of aligned points [B, N, 3] toward target [M, 3]: NN pulls in both directions, smoothed
    over the instance's k-NN graph ``neighbours`` [B, N, k]; returns the deformed points [B, N, 3]."""
    batch = points.shape[0]
    tgt = target.unsqueeze(0).expand(batch, -1, -1)
    x = points.clone()
    for _ in range(iterations):
        d = torch.cdist(x, tgt).square_()
        pull = gather_points(tgt, d.argmin(dim=2)) - x  # [B, N, 3]
        nn_ts = d.argmin(dim=1)  # [B, M]
        push = torch.zeros_like(x)
        hits = torch.zeros_like(x[..., :1])
        push.scatter_add_(1, nn_ts.unsqueeze(-1).expand(-1, -1, 3), tgt - gather_points(x, nn_ts))
        hits.scatter_add_(1, nn_ts.unsqueeze(-1), torch.ones_like(tgt[..., :1]))
        field = 0.5 * (pull + push / hits.clamp(min=1.0))
        x = x + step * smooth_field(field, neighbours, smooth_rounds)
    return x


def kabsch(source: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Best rigid map (row-vector form ``y = x @ R + t``) of paired points [B, P, 3] → [B, P, 3]:
    (R [B, 3, 3], t [B, 3])."""
    sc, tc = source.mean(dim=1, keepdim=True), target.mean(dim=1, keepdim=True)
    h = (source - sc).transpose(1, 2) @ (target - tc)  # [B, 3, 3]
    u, _, vt = torch.linalg.svd(h.double())
    d = torch.sign(torch.linalg.det(u @ vt))
    fix = torch.diag_embed(torch.stack([torch.ones_like(d), torch.ones_like(d), d], dim=-1))
    rot = (u @ fix @ vt).to(source.dtype)
    return rot, (tc - sc @ rot).squeeze(1)


def patch_icp(patch: torch.Tensor, patch_normals: torch.Tensor, target: torch.Tensor, target_normals: torch.Tensor,
              init_rot: torch.Tensor, init_shift: torch.Tensor, *, iterations: int, normal_weight: float
              ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Rigid multi-start ICP of a template patch onto each instance, one-sided (patch → instance).

    Args:
        patch, patch_normals: [P, 3] template patch points and unit normals.
        target, target_normals: [B, N, 3] aligned instance points and normals.
        init_rot, init_shift: [S, 3, 3], [S, 3] start maps (``x' = x @ R + t``) tried for every instance, or
            [B, S, 3, 3], [B, S, 3] starts per instance.
        normal_weight: weight [m²] of ``1 - n'·n`` in the matching distance.
    Returns:
        (R [B, 3, 3], t [B, 3], cost [B]) of the best start per instance; cost = mean matching distance [m²].
    """
    batch = target.shape[0]
    if init_rot.dim() == 3:  # shared starts
        init_rot = init_rot.unsqueeze(0).expand(batch, -1, -1, -1)
        init_shift = init_shift.unsqueeze(0).expand(batch, -1, -1)
    starts = init_rot.shape[1]
    rot = init_rot.reshape(batch * starts, 3, 3)
    shift = init_shift.reshape(batch * starts, 3)
    tgt = target.repeat_interleave(starts, dim=0)
    tgt_n = target_normals.repeat_interleave(starts, dim=0)
    src = patch.unsqueeze(0).expand(batch * starts, -1, -1)
    src_n = patch_normals.unsqueeze(0).expand(batch * starts, -1, -1)

    def match(r, t):
        moved = src @ r + t[:, None]
        d = torch.cdist(moved, tgt).square_() + normal_weight * (1.0 - (src_n @ r) @ tgt_n.transpose(1, 2))
        value, index = d.min(dim=2)
        return value.mean(dim=1), index

    for _ in range(iterations):
        _, index = match(rot, shift)
        rot, shift = kabsch(src, gather_points(tgt, index))
    cost, _ = match(rot, shift)
    best = cost.reshape(batch, starts).argmin(dim=1)
    flat = torch.arange(batch, device=target.device) * starts + best
    return rot[flat], shift[flat], cost[flat]
