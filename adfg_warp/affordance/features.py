"""Per-point features for dense template matching: a geometric default and a file adapter for learned features.

Every extractor has ``features(points [N, 3], normals [N, 3]) -> [N, D] float32``. Template-relative extractors are
first ``fit`` on the category template; their features of any instance are then directly comparable with
``template_features()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
import torch

from adfg_warp.affordance import geometry as geo
from adfg_warp.errors import AssetError, ConfigError
from adfg_warp.rotations import matrix_from_axis_angle

ALIGNMENTS = ("none", "moments", "flips", "icp")
"""How an instance is brought into the template's frame:

* ``none`` — raw input coordinates (not rotation invariant; a baseline only);
* ``moments`` — principal frame, axis signs from third moments (no template needed);
* ``flips`` — principal frame, the 4 proper sign flips tried, the best Chamfer match to the template kept;
* ``icp`` — axis permutations/flips (see ``GeometricConfig.hypotheses``) as hypotheses, each refined by affine ICP,
  the best kept (by a dense two-sided Chamfer); symmetric templates get a final fine spin search.
"""


@runtime_checkable
class FeatureExtractor(Protocol):
    """Anything that maps a sampled surface to per-point features."""

    name: str

    def features(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Features [N, D] float32 of points [N, 3] [m] with outward unit normals [N, 3]."""
        ...


@dataclass(frozen=True)
class GeometricConfig:
    """Settings of :class:`GeometricFeatures` (defaults = ``configs/affordance.yaml`` → ``features``)."""

    alignment: str = "icp"
    """One of :data:`ALIGNMENTS`."""
    align_points: int = 512
    """Points used to estimate the alignment (a seeded subsample)."""
    icp_iterations: int = 30
    """Affine ICP rounds in total."""
    icp_coarse_iterations: int = 8
    """Rounds run for every hypothesis before only the best ``icp_keep`` per instance go on."""
    icp_keep: int = 4
    icp_coarse_points: int = 128
    """Points (of ``align_points``, a random subset) used in the coarse rounds."""
    icp_ridge: float = 0.05
    """Pull of the affine map toward the initial rotation+scale (dimensionless)."""
    icp_normal_weight: float = 0.05
    """Weight of the normal difference in ICP matching, in units of the template extent squared."""
    hypotheses: str = "dense"
    """``dense``: the 24 signed axis permutations each tilted by 0 or ±``hypothesis_tilt_deg`` about each axis (168);
    ``all``: the 24 signed axis permutations; ``flips``: only the 4 sign flips of the principal order."""
    hypothesis_tilt_deg: float = 30.0
    symmetry_ratio: float = 1.15
    """Two principal extents (standard deviations) of the template closer than this ratio make it symmetric about
    the third axis; ``dense`` hypotheses then spin about that axis instead of tilting."""
    symmetry_step_deg: float = 20.0
    """Spin step [deg] of the hypotheses of a symmetric template."""
    symmetry_fine_deg: float = 5.0
    """After ICP, a symmetric instance is spun about the axis in these steps [deg] to the best dense match
    (0 = off)."""
    emphasis: float = 8.0
    """How much more likely a point with weight 1 (vs 0) is to be in the alignment subsample (template side; see
    ``fit(weights=)``); > 1 makes ICP fit the emphasised part (the functional part) more closely."""
    nonrigid_iterations: int = 0
    """Rounds of smoothed non-rigid drift after the affine fit (0 = off)."""
    nonrigid_smooth: int = 8
    nonrigid_step: float = 0.5
    neighbour_count: int = 16
    """k of the instance's k-NN graph (local descriptors, non-rigid smoothing)."""
    weight_xyz: float = 1.0
    """Weight of aligned coordinates / template extent."""
    weight_normal: float = 0.1
    """Weight of aligned unit normals."""
    weight_curvature: float = 0.0
    """Weight of surface variation λ_min / Σλ of the local covariance."""
    weight_fpfh: float = 0.3
    """Weight of the 15-bin FPFH-like normal-angle histogram."""
    weight_hks: float = 0.0
    """Weight of heat-kernel-signature features (k-NN graph Laplacian, scipy; CPU)."""
    hks_eigen_count: int = 32
    hks_times: int = 6

    def __post_init__(self) -> None:
        if self.alignment not in ALIGNMENTS:
            raise ConfigError(f"affordance.features.alignment: {self.alignment!r} is not one of "
                              f"{', '.join(ALIGNMENTS)}")
        if self.hypotheses not in ("dense", "all", "flips"):
            raise ConfigError(f"affordance.features.hypotheses: {self.hypotheses!r} must be dense, all or flips")
        for name in ("align_points", "neighbour_count"):
            if getattr(self, name) < 4:
                raise ConfigError(f"affordance.features.{name}: must be >= 4, got {getattr(self, name)}")

    @classmethod
    def from_dict(cls, data: dict) -> GeometricConfig:
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known
        if unknown:
            raise ConfigError(f"affordance.features: unknown key(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**data)


def _as_tensor(array, device: str) -> torch.Tensor:
    return torch.as_tensor(np.asarray(array, dtype=np.float32), device=device)


def check_cloud(points: np.ndarray, normals: np.ndarray, *, name: str = "points") -> tuple[np.ndarray, np.ndarray]:
    """Validate points [N, 3] and normals [N, 3]; returns float32 copies or raises :class:`AssetError`."""
    points = np.asarray(points, dtype=np.float32)
    normals = np.asarray(normals, dtype=np.float32)
    if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 8:
        raise AssetError(f"{name}: points must have shape [N>=8, 3], got {points.shape}")
    if normals.shape != points.shape:
        raise AssetError(f"{name}: normals shape {normals.shape} must equal points shape {points.shape}")
    if not (np.all(np.isfinite(points)) and np.all(np.isfinite(normals))):
        raise AssetError(f"{name}: points or normals contain NaN/inf")
    return points, normals


def local_descriptors(points: torch.Tensor, normals: torch.Tensor, neighbours: torch.Tensor
                      ) -> tuple[torch.Tensor, torch.Tensor]:
    """Rotation-invariant local shape descriptors.

    Args:
        points, normals: [B, N, 3]; neighbours: [B, N, k] k-NN indices (self first).
    Returns:
        (surface variation λ_min/Σλ of the neighbourhood covariance [B, N, 1] in [0, 1/3],
         FPFH-like histogram [B, N, 15]: 5 bins each of the Darboux angles α, φ, θ, averaged with the neighbours'.)
    """
    nb = geo.gather_points(points, neighbours)  # [B, N, k, 3]
    centred = nb - nb.mean(dim=2, keepdim=True)
    cov = centred.transpose(2, 3) @ centred
    eig = torch.linalg.eigvalsh(cov.double()).to(points.dtype).clamp(min=0.0)
    curvature = (eig[..., :1] / eig.sum(dim=-1, keepdim=True).clamp(min=1e-20))
    # Darboux frame angles of each (point, neighbour) pair.
    u = normals.unsqueeze(2).expand_as(nb)
    diff = nb - points.unsqueeze(2)
    d = torch.nn.functional.normalize(diff, dim=-1)
    v = torch.nn.functional.normalize(torch.linalg.cross(u, d), dim=-1)
    w = torch.linalg.cross(u, v)
    n_q = geo.gather_points(normals, neighbours)
    alpha = (v * n_q).sum(-1)
    phi = (u * d).sum(-1)
    theta = torch.atan2((w * n_q).sum(-1), (u * n_q).sum(-1)) / torch.pi
    valid = (diff.norm(dim=-1) > 0).to(points.dtype)  # skip the point itself
    bins = 5
    hist = []
    for value in (alpha, phi, theta):
        index = ((value.clamp(-1.0, 1.0) + 1.0) * 0.5 * bins).long().clamp(max=bins - 1)
        one_hot = torch.nn.functional.one_hot(index, bins).to(points.dtype) * valid.unsqueeze(-1)
        hist.append(one_hot.sum(dim=2) / valid.sum(dim=2, keepdim=True).clamp(min=1.0))
    spfh = torch.cat(hist, dim=-1)  # [B, N, 15]
    fpfh = 0.5 * (spfh + geo.gather_points(spfh, neighbours[..., 1:]).mean(dim=2))
    return curvature, fpfh


def heat_kernel_signature(points: np.ndarray, neighbours: np.ndarray, *, eigen_count: int,
                          time_count: int) -> np.ndarray:
    """Heat-kernel signature [N, time_count] on the symmetric k-NN graph of points [N, 3] (neighbours [N, k]).

    Gaussian edge weights (σ = median edge length), normalised Laplacian, ``eigen_count`` smallest eigenpairs;
    times log-spaced over the spectrum; each time column normalised by its mean (scale invariance).
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    count, k = neighbours.shape
    rows = np.repeat(np.arange(count), k - 1)
    cols = neighbours[:, 1:].reshape(-1)
    dist = np.linalg.norm(points[rows] - points[cols], axis=1)
    sigma = max(float(np.median(dist)), 1e-12)
    weight = np.exp(-(dist / sigma) ** 2)
    adj = sp.coo_matrix((weight, (rows, cols)), shape=(count, count)).tocsr()
    adj = adj.maximum(adj.T)
    degree = np.asarray(adj.sum(axis=1)).reshape(-1)
    inv_sqrt = sp.diags(1.0 / np.sqrt(np.maximum(degree, 1e-12)))
    lap = sp.eye(count) - inv_sqrt @ adj @ inv_sqrt
    eig_count = min(eigen_count, count - 2)
    vals, vecs = spla.eigsh(lap.tocsc(), k=eig_count, sigma=-1e-3, which="LM", v0=np.ones(count))
    order = np.argsort(vals)
    vals, vecs = np.maximum(vals[order], 0.0), vecs[:, order]
    lam_lo, lam_hi = max(vals[1], 1e-6), max(vals[-1], 1e-5)
    times = np.geomspace(4.0 * np.log(10) / lam_hi, 4.0 * np.log(10) / lam_lo, time_count)
    hks = (vecs ** 2) @ np.exp(-np.outer(vals, times))  # [N, T]
    return (hks / np.maximum(hks.mean(axis=0, keepdims=True), 1e-20)).astype(np.float32)


@dataclass
class _Reference:
    points: torch.Tensor  # [M, 3] template in its principal frame
    normals: torch.Tensor
    align_points: torch.Tensor  # [Ma, 3] subsample for ICP
    align_normals: torch.Tensor
    extent: float
    std: torch.Tensor  # [3]
    features: torch.Tensor  # [M, D]


class GeometricFeatures:
    """Geometric per-point features relative to a category template (the default extractor).

    ``fit(template_points, template_normals)`` puts the template in its principal frame; ``features`` aligns any
    instance to it (see :data:`ALIGNMENTS`) and returns ``[weight_xyz · x / extent, weight_normal · n,
    weight_curvature · curvature, weight_fpfh · fpfh, weight_hks · hks]`` (components with weight 0 are left out).
    """

    name = "geometric"

    def __init__(self, config: GeometricConfig | None = None, *, device: str = "cpu", seed: int = 0) -> None:
        self.config = config or GeometricConfig()
        self.device = device
        self.seed = seed
        self._ref: _Reference | None = None
        self._symmetry_axis: int | None = None
        self.last_alignment: dict = {}
        """Diagnostics of the last ``align`` call (chosen hypothesis per instance, Chamfer / extent²); read-only."""

    # -- template ---------------------------------------------------------------------------------------------
    def fit(self, points: np.ndarray, normals: np.ndarray, weights: np.ndarray | None = None) -> GeometricFeatures:
        """Set the template (points [M, 3] [m], normals [M, 3]); returns self.

        ``weights`` [M] in [0, 1] marks points to emphasise in the alignment (sampled ``emphasis`` times more often
        into the alignment subsample), e.g. 1 on the functional part.
        """
        points, normals = check_cloud(points, normals, name="template")
        p = _as_tensor(points, self.device)[None]
        n = _as_tensor(normals, self.device)[None]
        centroid, axes = geo.pca_frame(p)
        local = (p - centroid[:, None]) @ axes
        local_n = n @ axes
        extent = float((local.amax(dim=1) - local.amin(dim=1)).max())
        rng = np.random.default_rng(self.seed)
        count = local.shape[1]
        prob = np.ones(count)
        if weights is not None:
            weights = np.asarray(weights, dtype=np.float64).reshape(-1)
            if weights.shape != (count,) or not np.all(np.isfinite(weights)) or np.any(weights < 0):
                raise AssetError(f"template weights: expected [{count}] finite values >= 0, got shape {weights.shape}")
            prob = 1.0 + (self.config.emphasis - 1.0) * np.clip(weights, 0.0, 1.0)
        order = rng.choice(count, size=min(self.config.align_points, count), replace=False, p=prob / prob.sum())
        pick = torch.as_tensor(order, device=self.device)
        std = local[0].std(dim=0)
        self._symmetry_axis = None
        ratio = self.config.symmetry_ratio
        if float(std[1] / std[2]) < ratio and float(std[0] / std[1]) >= ratio:
            self._symmetry_axis = 0
        elif float(std[0] / std[1]) < ratio and float(std[1] / std[2]) >= ratio:
            self._symmetry_axis = 2
        self._ref = _Reference(points=local[0], normals=local_n[0], align_points=local[0, pick],
                               align_normals=local_n[0, pick], extent=extent, std=local[0].std(dim=0),
                               features=torch.empty(0))
        self._ref.features = self._compose(local, local_n, p, n)[0]
        return self

    @property
    def fitted(self) -> bool:
        return self._ref is not None

    def template_features(self) -> np.ndarray:
        """Features [M, D] of the fitted template (in its own frame, no alignment)."""
        return self._require().features.cpu().numpy()

    def template_features_tensor(self) -> torch.Tensor:
        return self._require().features

    def template_points(self) -> torch.Tensor:
        """The template in its principal frame, [M, 3]."""
        return self._require().points

    def _require(self) -> _Reference:
        if self._ref is None:
            raise ConfigError("GeometricFeatures: call fit(template_points, template_normals) before features()")
        return self._ref

    # -- instances --------------------------------------------------------------------------------------------
    def features(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Features [N, D] float32 of one instance (points [N, 3] [m], outward normals [N, 3]), any pose."""
        points, normals = check_cloud(points, normals, name="instance")
        out = self.features_batch(_as_tensor(points, self.device)[None], _as_tensor(normals, self.device)[None])
        return out[0].cpu().numpy()

    def features_batch(self, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
        """Features [B, N, D] of a batch of instances, points/normals [B, N, 3] on this extractor's device."""
        return self.features_and_alignment(points, normals)[0]

    def features_and_alignment(self, points: torch.Tensor, normals: torch.Tensor
                               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(features [B, N, D], points aligned to the template frame [B, N, 3], aligned unit normals [B, N, 3])."""
        aligned, aligned_n = self.align(points, normals)
        return self._compose(aligned, aligned_n, points, normals), aligned, aligned_n

    @property
    def symmetry_axis(self) -> int | None:
        """Template principal axis (0 = longest, 2 = shortest) it is nearly symmetric about, or ``None``."""
        return self._symmetry_axis

    def template_normals(self) -> torch.Tensor:
        """The template's unit normals in its principal frame, [M, 3]."""
        return self._require().normals

    @property
    def template_extent(self) -> float:
        """Largest extent [m] of the template in its principal frame."""
        return self._require().extent

    def align(self, points: torch.Tensor, normals: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Instances [B, N, 3] mapped into the template's principal frame: (points [B, N, 3], unit normals)."""
        ref = self._require()
        cfg = self.config
        if cfg.alignment == "none":
            self.last_alignment = {"hypothesis": [0] * points.shape[0]}
            return points, normals
        centroid, axes = geo.pca_frame(points)
        local = (points - centroid[:, None]) @ axes
        local_n = normals @ axes
        if cfg.alignment == "moments":
            scale = ref.std / local.std(dim=1).clamp(min=1e-12)  # [B, 3]
            self.last_alignment = {"hypothesis": [0] * points.shape[0]}
            return local * scale[:, None], torch.nn.functional.normalize(local_n / scale[:, None], dim=-1)
        batch, count, _ = local.shape
        if cfg.alignment == "flips" or cfg.hypotheses == "flips":
            hyps = geo.sign_flips()
        elif cfg.hypotheses == "all":
            hyps = geo.proper_signed_permutations()
        elif self._symmetry_axis is not None:
            hyps = geo.spin_hypotheses(self._symmetry_axis, cfg.symmetry_step_deg)
        else:
            hyps = geo.dense_hypotheses(cfg.hypothesis_tilt_deg)
        hyps = hyps.to(points.device)  # [H, 3, 3]
        hcount = hyps.shape[0]
        rng = np.random.default_rng(self.seed + 1)
        pick = torch.as_tensor(rng.permutation(count)[:cfg.align_points], device=points.device)
        sub = local[:, pick]  # [B, S, 3]
        sub_n = local_n[:, pick]
        src = (sub.unsqueeze(1) @ hyps.unsqueeze(0)).reshape(batch * hcount, -1, 3)  # x' = x @ H
        src_n = (sub_n.unsqueeze(1) @ hyps.unsqueeze(0)).reshape(batch * hcount, -1, 3)
        scale = ref.std / src.std(dim=1).clamp(min=1e-12)  # per-axis scale, [B·H, 3]
        init = torch.zeros(batch * hcount, 4, 3, dtype=points.dtype, device=points.device)
        init[:, :3, :] = torch.diag_embed(scale)
        if cfg.alignment == "icp":
            # Coarse to fine: a few rounds for every hypothesis, then the rest for the best few of each instance.
            icp = dict(ridge=cfg.icp_ridge, target_normals=ref.align_normals,
                       normal_weight=cfg.icp_normal_weight * ref.extent ** 2)
            coarse = min(cfg.icp_coarse_iterations, cfg.icp_iterations)
            few = min(cfg.icp_coarse_points, src.shape[1])
            coarse_icp = {**icp, "target_normals": ref.align_normals[:few]}
            weights, cost = geo.affine_icp(src[:, :few], ref.align_points[:few], init, iterations=coarse,
                                           source_normals=src_n[:, :few], **coarse_icp)
            keep = min(cfg.icp_keep, hcount)
            if cfg.icp_iterations > coarse and keep < hcount:
                top = cost.reshape(batch, hcount).topk(keep, dim=1, largest=False).indices  # [B, keep]
                rows = (torch.arange(batch, device=points.device)[:, None] * hcount + top).reshape(-1)
                fine_w, fine_c = geo.affine_icp(src[rows], ref.align_points, weights[rows],
                                                iterations=cfg.icp_iterations - coarse, source_normals=src_n[rows],
                                                init_ridge=init[rows], **icp)
                weights = weights.clone()
                cost = torch.full_like(cost, float("inf"))
                weights[rows] = fine_w
                # Rank the survivors against the dense clouds on both sides (the subsample-to-subsample Chamfer
                # has a noise floor that hides small asymmetric features such as a button or a clip).
                full = (local.repeat_interleave(keep, dim=0) @ hyps[top.reshape(-1)]) @ fine_w[:, :3, :] \
                    + fine_w[:, 3:, :]
                sub_moved = _homogeneous(src[rows]) @ fine_w
                dense = geo.knn(sub_moved, ref.points, 1)[0].mean(dim=(1, 2)) \
                    + geo.knn(ref.align_points.unsqueeze(0).expand(len(rows), -1, -1), full, 1)[0].mean(dim=(1, 2))
                cost[rows] = dense
            elif cfg.icp_iterations > coarse:
                weights, cost = geo.affine_icp(src, ref.align_points, weights, iterations=cfg.icp_iterations - coarse,
                                               source_normals=src_n, init_ridge=init, **icp)
        else:
            weights = init
            cost = geo.chamfer(src * scale[:, None], ref.align_points)
        best = cost.reshape(batch, hcount).argmin(dim=1)  # [B]
        flat = torch.arange(batch, device=points.device) * hcount + best
        lin = hyps[best] @ weights[flat, :3, :]  # x_local @ H @ W_lin, [B, 3, 3]
        shift = weights[flat, 3, :]  # [B, 3]
        aligned = local @ lin + shift[:, None]
        aligned_n = torch.nn.functional.normalize(local_n @ torch.linalg.inv(lin.transpose(1, 2)), dim=-1)
        self.last_alignment = {"hypothesis": best.tolist(),
                               "chamfer": (cost.reshape(batch, hcount)[torch.arange(batch), best]
                                           / ref.extent ** 2).tolist()}
        if self._symmetry_axis is not None and cfg.alignment == "icp" and cfg.symmetry_fine_deg > 0:
            aligned, aligned_n = self._resolve_spin(aligned, aligned_n, pick)
        if cfg.nonrigid_iterations > 0:
            _, nb = geo.knn(points, points, cfg.neighbour_count)
            aligned = geo.nonrigid_refine(aligned, ref.points, nb, iterations=cfg.nonrigid_iterations,
                                          smooth_rounds=cfg.nonrigid_smooth, step=cfg.nonrigid_step)
        return aligned, aligned_n

    def _resolve_spin(self, aligned: torch.Tensor, aligned_n: torch.Tensor, pick: torch.Tensor
                      ) -> tuple[torch.Tensor, torch.Tensor]:
        """Spin aligned instances [B, N, 3] about the template's symmetry axis to the angle (step
        ``symmetry_fine_deg``) with the lowest dense two-sided Chamfer; small asymmetric parts decide."""
        ref, cfg = self._require(), self.config
        axis = np.eye(3)[self._symmetry_axis]
        angles = np.deg2rad(np.arange(0.0, 360.0 - 1e-6, cfg.symmetry_fine_deg))
        spins = torch.as_tensor(np.stack([matrix_from_axis_angle(axis, a).T for a in angles]), dtype=aligned.dtype,
                                device=aligned.device)  # row-vector form, [K, 3, 3]
        sub = aligned[:, pick]  # [B, S, 3]
        costs = []
        for start in range(0, len(spins), 8):
            rot = spins[start:start + 8]  # [k, 3, 3]
            k = rot.shape[0]
            moved_sub = (sub.unsqueeze(1) @ rot.unsqueeze(0)).reshape(-1, sub.shape[1], 3)
            moved_all = (aligned.unsqueeze(1) @ rot.unsqueeze(0)).reshape(-1, aligned.shape[1], 3)
            tmpl_sub = ref.align_points.unsqueeze(0).expand(moved_all.shape[0], -1, -1)
            cost = (geo.knn(moved_sub, ref.points, 1)[0].mean(dim=(1, 2))
                    + geo.knn(tmpl_sub, moved_all, 1)[0].mean(dim=(1, 2)))
            costs.append(cost.reshape(-1, k))
        best = torch.cat(costs, dim=1).argmin(dim=1)  # [B]
        rot = spins[best]
        return aligned @ rot, aligned_n @ rot

    def _compose(self, aligned: torch.Tensor, aligned_n: torch.Tensor, raw: torch.Tensor, raw_n: torch.Tensor
                 ) -> torch.Tensor:
        cfg = self.config
        ref = self._require()
        parts = []
        if cfg.weight_xyz > 0:
            parts.append(cfg.weight_xyz * aligned / ref.extent)
        if cfg.weight_normal > 0:
            parts.append(cfg.weight_normal * aligned_n)
        if cfg.weight_curvature > 0 or cfg.weight_fpfh > 0 or cfg.weight_hks > 0:
            _, nb = geo.knn(raw, raw, cfg.neighbour_count)
            if cfg.weight_curvature > 0 or cfg.weight_fpfh > 0:
                # Computed in the input frame: rotation invariant by construction.
                curvature, fpfh = local_descriptors(raw, raw_n, nb)
                if cfg.weight_curvature > 0:
                    parts.append(cfg.weight_curvature * 3.0 * curvature)
                if cfg.weight_fpfh > 0:
                    parts.append(cfg.weight_fpfh * fpfh)
            if cfg.weight_hks > 0:
                hks = [heat_kernel_signature(raw[b].cpu().numpy(), nb[b].cpu().numpy(),
                                             eigen_count=cfg.hks_eigen_count, time_count=cfg.hks_times)
                       for b in range(raw.shape[0])]
                hks = torch.as_tensor(np.log(np.maximum(np.stack(hks), 1e-6)), device=raw.device)
                parts.append(cfg.weight_hks * hks)
        if not parts:
            raise ConfigError("affordance.features: every feature weight is 0; set weight_xyz or another weight > 0")
        return torch.cat(parts, dim=-1).float()


def _homogeneous(points: torch.Tensor) -> torch.Tensor:
    return torch.cat([points, torch.ones_like(points[..., :1])], dim=-1)


class FileFeatures:
    """Per-point features computed elsewhere (e.g. DINOv2-distilled 3D features), read from ``.npy`` or ``.h5``.

    The file holds a [N, D] float array for the N points it was computed on; an ``.h5`` file keeps it in dataset
    ``key`` (default ``features``). ``features(points, normals)`` checks N against the points and returns the array.
    """

    name = "file"

    def __init__(self, path: str | Path, *, key: str = "features") -> None:
        self.path = Path(path)
        self.key = key
        self._data = load_feature_file(self.path, key=key)

    @property
    def dim(self) -> int:
        return int(self._data.shape[1])

    def features(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        count = np.asarray(points).shape[0]
        if self._data.shape[0] != count:
            raise AssetError(f"{self.path}: holds features for {self._data.shape[0]} points but {count} points were "
                             f"given; compute the features on the same sampled points (same count and seed)")
        return self._data


def load_feature_file(path: str | Path, *, key: str = "features") -> np.ndarray:
    """Read a [N, D] float feature array from ``.npy`` or ``.h5``/``.hdf5`` (dataset ``key``), as float32.

    Raises :class:`AssetError` naming the file when it is missing, unreadable, not 2-D, empty or not finite.
    """
    path = Path(path)
    if not path.is_file():
        raise AssetError(f"{path}: feature file not found")
    suffix = path.suffix.lower()
    try:
        if suffix == ".npy":
            data = np.load(path, allow_pickle=False)
        elif suffix in (".h5", ".hdf5"):
            import h5py

            with h5py.File(path, "r") as handle:
                if key not in handle:
                    raise AssetError(f"{path}: no dataset {key!r}; found {sorted(handle.keys())}; pass key=")
                data = np.asarray(handle[key])
        else:
            raise AssetError(f"{path}: unsupported feature file type {suffix!r}; use .npy or .h5")
    except AssetError:
        raise
    except Exception as exc:
        raise AssetError(f"{path}: cannot read features ({exc.__class__.__name__}: {exc})") from None
    if data.ndim != 2 or data.shape[0] == 0 or data.shape[1] == 0:
        raise AssetError(f"{path}: features must have shape [N, D] with N, D >= 1, got {data.shape}")
    if not np.issubdtype(data.dtype, np.number):
        raise AssetError(f"{path}: features must be numeric, got dtype {data.dtype}")
    data = data.astype(np.float32)
    bad = ~np.isfinite(data)
    if bad.any():
        rows = np.unique(np.nonzero(bad)[0])
        raise AssetError(f"{path}: features contain NaN/inf in {rows.size} row(s) (first: {rows[:5].tolist()}); "
                         f"recompute them or drop those points")
    return data


def save_feature_file(path: str | Path, features: np.ndarray, *, key: str = "features") -> Path:
    """Write features [N, D] to ``.npy`` or ``.h5`` (dataset ``key``); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    features = np.asarray(features, dtype=np.float32)
    if path.suffix.lower() == ".npy":
        np.save(path, features)
    elif path.suffix.lower() in (".h5", ".hdf5"):
        import h5py

        with h5py.File(path, "w") as handle:
            handle.create_dataset(key, data=features)
    else:
        raise AssetError(f"{path}: unsupported feature file type; use .npy or .h5")
    return path
