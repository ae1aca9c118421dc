"""Dense label transfer template → instance: feature-space nearest neighbours, mutual-NN, k-NN label voting.

Batched torch: instances are [B, N, ·] tensors, the template is shared; CPU and CUDA alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from scipy.spatial import cKDTree

from adfg_warp.affordance import geometry as geo
from adfg_warp.affordance.features import FeatureExtractor, GeometricFeatures, check_cloud
from adfg_warp.affordance.sampling import check_mesh
from adfg_warp.errors import AssetError, ConfigError
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.rotations import matrix_from_axis_angle

LABEL_COUNT = len(PartLabel)


@dataclass(frozen=True)
class TransferConfig:
    """Settings of the matching step (defaults = ``configs/affordance.yaml`` → ``transfer``)."""

    mutual: bool = False
    """Keep only mutual nearest neighbours as seeds; other points take labels by voting from the seeds."""
    vote_k: int = 1
    """k of the instance-surface k-NN label vote (1 = no smoothing)."""
    vote_rounds: int = 1
    """How many times the vote is repeated."""
    match_k: int = 1
    """Template neighbours per instance point in feature space (their labels are averaged)."""
    part_refine: bool = True
    """After the global alignment, fit the template's functional part with its surroundings (a patch) rigidly to
    each instance (multi-start ICP) and label the instance points the patch covers from the fitted patch."""
    part_margin: float = 0.1
    """Patch = template points within (functional part radius + margin · template extent) of its centre."""
    part_iterations: int = 15
    part_tilt_deg: float = 15.0
    """Start rotations about the patch centre: identity and ± this about each axis (non-symmetric templates);
    symmetric templates spin about their axis in ``part_spin_deg`` steps, each also flipped end over end."""
    part_spin_deg: float = 30.0
    part_shift: float = 0.15
    """Start moves of the patch: up to ± this · template extent along each axis (only along the axis when symmetric)."""
    part_shift_steps: int = 7
    part_coarse_points: int = 96
    part_coarse_iterations: int = 6
    part_normal_weight: float = 0.02
    """Weight of the normal term in patch matching, in units of the template extent squared."""
    part_gate: float = 0.03
    """Instance points closer than this · template extent to the fitted patch take the patch's labels."""

    def __post_init__(self) -> None:
        for name in ("vote_k", "vote_rounds", "match_k", "part_iterations"):
            if getattr(self, name) < 1:
                raise ConfigError(f"affordance.transfer.{name}: must be >= 1, got {getattr(self, name)}")

    @classmethod
    def from_dict(cls, data: dict) -> TransferConfig:
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known
        if unknown:
            raise ConfigError(f"affordance.transfer: unknown key(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**data)


@dataclass(frozen=True)
class TransferResult:
    """Labels of one instance from the template."""

    point_labels: np.ndarray
    """:class:`PartLabel` per sampled point, shape [N] int8."""
    points: np.ndarray
    """The sampled points [m], shape [N, 3] float32 (in the instance's own frame)."""
    normals: np.ndarray
    """Their outward normals, [N, 3]."""
    face_labels: np.ndarray | None = None
    """:class:`PartLabel` per mesh face, shape [F] int8, when the mesh was given."""

    @property
    def func_points(self) -> np.ndarray:
        """Functional part point set A_O_F, [Nf, 3]."""
        return self.points[self.point_labels == PartLabel.FUNCTIONAL]

    @property
    def func_normals(self) -> np.ndarray:
        return self.normals[self.point_labels == PartLabel.FUNCTIONAL]

    @property
    def grasp_points(self) -> np.ndarray:
        """Grasping part point set A_O_G, [Ng, 3]."""
        return self.points[self.point_labels == PartLabel.GRASP]


def match_labels(instance_features: torch.Tensor, template_features: torch.Tensor, template_labels: torch.Tensor,
                 instance_points: torch.Tensor, config: TransferConfig) -> torch.Tensor:
    """Per-point label votes [B, N, 3] (rows sum to 1) from dense feature matching.

    Args:
        instance_features: [B, N, D]; template_features: [M, D]; template_labels: [M] int64.
        instance_points: [B, N, 3] positions (for the surface vote; any frame).
    """
    batch = instance_features.shape[0]
    tmpl = template_features.unsqueeze(0).expand(batch, -1, -1)
    one_hot = torch.nn.functional.one_hot(template_labels, LABEL_COUNT).to(instance_features.dtype)
    one_hot = one_hot.unsqueeze(0).expand(batch, -1, -1)
    _, nn_it = geo.knn(instance_features, tmpl, config.match_k)  # [B, N, k]
    votes = geo.gather_points(one_hot, nn_it).mean(dim=2)  # [B, N, 3]
    need_graph = config.mutual or config.vote_k > 1
    if need_graph:
        _, surface_nb = geo.knn(instance_points, instance_points, config.vote_k)
    if config.mutual:
        _, nn_ti = geo.knn(tmpl, instance_features, 1)  # template → instance
        back = torch.gather(nn_ti[..., 0], 1, nn_it[..., 0])  # [B, N]: NN of my NN
        seed = (back == torch.arange(back.shape[1], device=back.device)).to(votes.dtype).unsqueeze(-1)
        seeded = votes * seed
        for _ in range(64):  # propagate seed labels over the surface until every point has a vote
            covered = seed.squeeze(-1) > 0
            if bool(covered.all()):
                break
            spread = geo.gather_points(seeded, surface_nb).sum(dim=2)
            cover = geo.gather_points(seed, surface_nb).sum(dim=2)
            fill = (~covered).unsqueeze(-1) & (cover > 0)
            seeded = torch.where(fill, spread / cover.clamp(min=1e-12), seeded)
            seed = torch.where(fill, torch.ones_like(seed), seed)
        votes = torch.where(seed > 0, seeded, votes)
    if config.vote_k > 1:
        for _ in range(config.vote_rounds):
            votes = geo.gather_points(votes, surface_nb).mean(dim=2)
    return votes


def face_labels_from_points(vertices: np.ndarray, faces: np.ndarray, points: np.ndarray, point_labels: np.ndarray,
                            *, k: int = 5) -> np.ndarray:
    """Per-face labels [F] int8: the majority label of the k sampled points nearest to each face centroid."""
    centroids = vertices[faces].mean(axis=1)
    k = min(k, points.shape[0])
    _, index = cKDTree(points).query(centroids, k=k)
    index = index.reshape(len(centroids), k)
    counts = np.stack([(point_labels[index] == label).sum(axis=1) for label in range(LABEL_COUNT)], axis=1)
    return counts.argmax(axis=1).astype(np.int8)


class AffordanceTransfer:
    """A category template (sampled points, normals, labels) with a fitted feature extractor, ready to label
    instances in any pose.

    Args:
        points, normals: template surface samples [M, 3] [m] and outward normals.
        labels: :class:`PartLabel` per template point, [M].
        extractor: a :class:`GeometricFeatures` (fitted here on the template) or any :class:`FeatureExtractor`
            whose features of template and instance are comparable (e.g. learned features from files; then pass
            ``template_features``).
        template_features: [M, D] features of the template for non-geometric extractors.
    """

    def __init__(self, points: np.ndarray, normals: np.ndarray, labels: np.ndarray, *,
                 extractor: FeatureExtractor | None = None, config: TransferConfig | None = None,
                 template_features: np.ndarray | None = None, device: str = "cpu") -> None:
        points, normals = check_cloud(points, normals, name="template")
        labels = np.asarray(labels)
        if labels.shape != (points.shape[0],) or not np.all(np.isin(labels, (0, 1, 2))):
            raise AssetError(f"template labels: expected [{points.shape[0]}] PartLabel values 0/1/2, got shape "
                             f"{labels.shape}")
        if not np.any(labels == PartLabel.FUNCTIONAL):
            raise AssetError("template labels: no FUNCTIONAL point; label the template's functional part first")
        self.device = device
        self.config = config or TransferConfig()
        self.extractor = extractor if extractor is not None else GeometricFeatures(device=device)
        self.template_points = points
        self.template_labels = torch.as_tensor(labels.astype(np.int64), device=device)
        if isinstance(self.extractor, GeometricFeatures):
            self.extractor.fit(points, normals, weights=(labels == PartLabel.FUNCTIONAL).astype(np.float64))
            self.template_features = self.extractor.template_features_tensor()
        else:
            if template_features is None:
                template_features = self.extractor.features(points, normals)
            self.template_features = torch.as_tensor(np.asarray(template_features, dtype=np.float32), device=device)
        if self.template_features.shape[0] != points.shape[0]:
            raise AssetError(f"template features: {self.template_features.shape[0]} rows for {points.shape[0]} points")

    def transfer_batch(self, points: torch.Tensor, normals: torch.Tensor,
                       features: torch.Tensor | None = None) -> torch.Tensor:
        """Labels [B, N] int64 of instances points/normals [B, N, 3] (tensors on this transfer's device)."""
        aligned = None
        if features is None:
            if not isinstance(self.extractor, GeometricFeatures):
                raise ConfigError("transfer_batch: pass features= for a non-geometric extractor")
            features, aligned, aligned_n = self.extractor.features_and_alignment(points, normals)
        if features.shape[-1] != self.template_features.shape[-1]:
            raise AssetError(f"instance features have D={features.shape[-1]}, template has "
                             f"D={self.template_features.shape[-1]}; use the same extractor for both")
        votes = match_labels(features, self.template_features, self.template_labels, points, self.config)
        labels = votes.argmax(dim=-1)
        if aligned is not None and self.config.part_refine:
            labels = self._refine_part(labels, aligned, aligned_n)
        return labels

    def _refine_part(self, labels: torch.Tensor, aligned: torch.Tensor, aligned_n: torch.Tensor) -> torch.Tensor:
        """Relabel the instance points covered by the template's functional patch after a local rigid fit."""
        cfg, ext = self.config, self.extractor
        tpts, tnrm, extent = ext.template_points(), ext.template_normals(), ext.template_extent
        func = self.template_labels == int(PartLabel.FUNCTIONAL)
        centre = tpts[func].mean(dim=0)
        radius = float((tpts[func] - centre).norm(dim=1).max()) + cfg.part_margin * extent
        in_patch = (tpts - centre).norm(dim=1) <= radius
        patch, patch_n, patch_labels = tpts[in_patch], tnrm[in_patch], self.template_labels[in_patch]
        if ext.symmetry_axis is not None:
            axis = np.eye(3)[ext.symmetry_axis]
            pivot = np.zeros(3)
            angles = np.deg2rad(np.arange(0.0, 360.0 - 1e-6, cfg.part_spin_deg))
            # Spins about the axis, each also end-over-end (the two ends of a symmetric shape can look alike).
            flip = matrix_from_axis_angle(np.eye(3)[(ext.symmetry_axis + 1) % 3], np.pi)
            turns = [f @ matrix_from_axis_angle(axis, a) for f in (np.eye(3), flip) for a in angles]
            steps = np.linspace(-cfg.part_shift, cfg.part_shift, cfg.part_shift_steps) * extent
            moves = [axis * step for step in steps]
        else:
            pivot = centre.cpu().numpy().astype(np.float64)
            tilt = np.deg2rad(cfg.part_tilt_deg)
            turns = [np.eye(3)] + [matrix_from_axis_angle(np.eye(3)[a], s * tilt) for a in range(3) for s in (1, -1)]
            steps = np.linspace(-cfg.part_shift, cfg.part_shift, cfg.part_shift_steps) * extent
            moves = [np.zeros(3)] + [np.eye(3)[a] * step for a in range(3) for step in steps if step != 0.0]
        # Row-vector form about the pivot c, then a move m: x' = (x - c) @ R^T + c + m.
        rot = np.stack([m.T for m in turns for _ in moves])
        shift = np.stack([pivot - pivot @ m.T + move for m in turns for move in moves])
        rot = torch.as_tensor(rot, dtype=aligned.dtype, device=aligned.device)
        shift = torch.as_tensor(shift, dtype=aligned.dtype, device=aligned.device)
        weight = cfg.part_normal_weight * extent ** 2
        # Coarse: every start with a subsample of the patch (functional points first); fine: the best start.
        order = torch.argsort((patch_labels != int(PartLabel.FUNCTIONAL)).to(torch.int64) * 2
                              + torch.rand(len(patch_labels),
                                           generator=torch.Generator().manual_seed(0)).to(patch.device),
                              stable=True)
        few = order[:cfg.part_coarse_points]
        rot, shift, _ = geo.patch_icp(patch[few], patch_n[few], aligned, aligned_n, rot, shift,
                                      iterations=cfg.part_coarse_iterations, normal_weight=weight)
        rot, shift, _ = geo.patch_icp(patch, patch_n, aligned, aligned_n, rot[:, None], shift[:, None],
                                      iterations=cfg.part_iterations, normal_weight=weight)
        fitted = patch @ rot + shift[:, None]  # [B, P, 3]
        fitted_n = patch_n @ rot
        w_n = ext.config.weight_normal
        query = torch.cat([aligned / extent, w_n * aligned_n], dim=-1)
        _, index = geo.knn(query, torch.cat([fitted / extent, w_n * fitted_n], dim=-1), 1)  # instance → patch
        index = index[..., 0]
        gap = (aligned - geo.gather_points(fitted, index)).norm(dim=-1)
        covered = gap <= cfg.part_gate * extent
        patch_label = patch_labels[index]
        return torch.where(covered, patch_label, labels)

    def transfer(self, points: np.ndarray, normals: np.ndarray, *, features: np.ndarray | None = None,
                 vertices: np.ndarray | None = None, faces: np.ndarray | None = None) -> TransferResult:
        """Label one instance (points [N, 3] [m], normals [N, 3]); with the mesh also per-face labels."""
        points, normals = check_cloud(points, normals, name="instance")
        p = torch.as_tensor(points, device=self.device)[None]
        n = torch.as_tensor(normals, device=self.device)[None]
        if features is None and not isinstance(self.extractor, GeometricFeatures):
            features = self.extractor.features(points, normals)
        f = (None if features is None
             else torch.as_tensor(np.asarray(features, dtype=np.float32), device=self.device)[None])
        labels = self.transfer_batch(p, n, f)[0].cpu().numpy().astype(np.int8)
        face_labels = None
        if vertices is not None and faces is not None:
            vertices, faces = check_mesh(vertices, faces, name="instance mesh")
            face_labels = face_labels_from_points(vertices, faces, points, labels)
        return TransferResult(point_labels=labels, points=points, normals=normals, face_labels=face_labels)


class CategoryLabeler:
    """Labels unlabelled assets of one category from a template (default: the category's procedural object of
    generator seed 0, whose part labels are exact), with the settings of ``configs/affordance.yaml``."""

    def __init__(self, category: str, *, template: ObjectAsset | None = None, config: dict | None = None,
                 seed: int = 0, device: str = "cpu") -> None:
        from adfg_warp.affordance.annotate import labels_from_asset
        from adfg_warp.affordance.features import GeometricConfig, GeometricFeatures
        from adfg_warp.affordance.sampling import sample_surface
        from adfg_warp.config import load_stage_config

        if template is None:
            from adfg_warp.objects.generators import generate

            template = generate(category, 0)
        self.cfg = config or load_stage_config("affordance")
        self.seed = seed
        self.template = template
        samples = sample_surface(template.vertices, template.faces, int(self.cfg["sample"]["template_point_count"]),
                                 seed=seed, name=template.name)
        labels = labels_from_asset(template)[samples.face_index]
        self.engine = AffordanceTransfer(
            samples.points, samples.normals, labels,
            extractor=GeometricFeatures(GeometricConfig.from_dict(self.cfg["features"]), device=device, seed=seed),
            config=TransferConfig.from_dict(self.cfg["transfer"]), device=device)

    def label(self, asset: ObjectAsset) -> ObjectAsset:
        """A copy of ``asset`` with per-face labels transferred from the template."""
        from adfg_warp.affordance.sampling import sample_surface

        samples = sample_surface(asset.vertices, asset.faces, int(self.cfg["sample"]["point_count"]), seed=self.seed,
                                 name=asset.name)
        result = self.engine.transfer(samples.points, samples.normals, vertices=asset.vertices, faces=asset.faces)
        if not np.any(result.face_labels == PartLabel.FUNCTIONAL) or not np.any(result.face_labels == PartLabel.GRASP):
            raise AssetError(f"{asset.source}: template transfer found no functional or no grasping faces; label it "
                             "with `adfg-warp affordance annotate ... --from-regions` instead")
        return ObjectAsset(name=asset.name, category=asset.category, vertices=asset.vertices, faces=asset.faces,
                           face_labels=result.face_labels, source=asset.source, seed=asset.seed,
                           meta={**asset.meta, "labels_from_template": self.template.name})
