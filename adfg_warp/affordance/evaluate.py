"""Affordance transfer accuracy on procedural objects (ground truth known): a random template per category,
randomly rotated and shifted instances, the paper's accuracy |P̂ ∩ P_gt| / |P̂| and the error ratio."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from adfg_warp.affordance.annotate import labels_from_asset
from adfg_warp.affordance.features import GeometricConfig, GeometricFeatures
from adfg_warp.affordance.metrics import MOSTLY_MISSED_RECALL, object_scores, summarize
from adfg_warp.affordance.sampling import sample_surface
from adfg_warp.affordance.transfer import AffordanceTransfer, TransferConfig
from adfg_warp.errors import ConfigError
from adfg_warp.objects.asset import ObjectAsset

PAPER_FUNC_ACCURACY = 0.911
"""ScaleADFG's category-average functional-part accuracy (Table "Evaluation for Dataset Quality")."""
PAPER_GRASP_ACCURACY = 0.877
"""ScaleADFG's category-average grasping-part accuracy."""


@dataclass(frozen=True)
class EvalSettings:
    """What one evaluation run does (defaults = ``configs/affordance.yaml`` → ``eval`` and ``sample``)."""

    count: int = 200
    """Instances per category (the template is not among them)."""
    point_count: int = 2048
    """Surface samples per instance."""
    template_point_count: int = 4096
    """Surface samples on the template (denser than instances: finer label resolution for the NN match)."""
    batch_size: int = 8
    """Instances transferred per batched call."""
    rotate: bool = True
    """Apply a uniformly random rotation (and a random shift of up to one extent) to every instance."""

    def __post_init__(self) -> None:
        if self.count < 1 or self.point_count < 64 or self.batch_size < 1:
            raise ConfigError("affordance eval: need count >= 1, point_count >= 64, batch_size >= 1")


def random_pose(points: np.ndarray, normals: np.ndarray, rng: np.random.Generator, extent: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Points/normals [N, 3] under a uniform random rotation and a random shift in [-extent, extent]³."""
    rot = Rotation.random(random_state=rng).as_matrix().astype(np.float32)
    shift = rng.uniform(-extent, extent, 3).astype(np.float32)
    return points @ rot.T + shift, normals @ rot.T


def labelled_samples(asset: ObjectAsset, point_count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points [N, 3], normals [N, 3], ground-truth labels [N] int8) sampled on a labelled asset."""
    samples = sample_surface(asset.vertices, asset.faces, point_count, seed=seed, name=asset.name)
    return samples.points, samples.normals, labels_from_asset(asset)[samples.face_index]


def evaluate_category(category: str, generate: Callable[[str, int], ObjectAsset], *, seed: int,
                      settings: EvalSettings, features: GeometricConfig, transfer: TransferConfig,
                      device: str = "cpu", progress: Callable[[int], None] | None = None) -> dict:
    """Scores of template → instance transfer for one category.

    The template seed and the ``count`` instance seeds are drawn from ``seed`` (disjoint); every instance is
    randomly posed. Returns :func:`summarize` of the per-object scores plus ``template_seed`` and ``seconds``.
    """
    rng = np.random.default_rng([seed, sum(map(ord, category))])
    seeds = rng.choice(1_000_000, settings.count + 1, replace=False)
    template_seed, instance_seeds = int(seeds[0]), [int(s) for s in seeds[1:]]
    template = generate(category, template_seed)
    t_points, t_normals, t_labels = labelled_samples(template, settings.template_point_count, template_seed)
    extractor = GeometricFeatures(features, device=device, seed=seed)
    engine = AffordanceTransfer(t_points, t_normals, t_labels, extractor=extractor, config=transfer, device=device)
    rows: list[dict] = []
    start = time.perf_counter()
    for begin in range(0, len(instance_seeds), settings.batch_size):
        chunk = instance_seeds[begin:begin + settings.batch_size]
        points, normals, truth = [], [], []
        for inst_seed in chunk:
            asset = generate(category, inst_seed)
            p, n, gt = labelled_samples(asset, settings.point_count, inst_seed)
            if settings.rotate:
                p, n = random_pose(p, n, np.random.default_rng([seed, inst_seed]), asset.extent)
            points.append(p)
            normals.append(n)
            truth.append(gt)
        labels = engine.transfer_batch(torch.as_tensor(np.stack(points), device=device),
                                       torch.as_tensor(np.stack(normals), device=device)).cpu().numpy()
        rows.extend(object_scores(pred, gt) for pred, gt in zip(labels, truth))
        if progress is not None:
            progress(len(chunk))
    out = summarize(rows)
    out.update(category=category, template_seed=template_seed, seconds=time.perf_counter() - start)
    return out


def format_table(results: list[dict]) -> str:
    """A plain-text table like the paper's "Evaluation for Dataset Quality", with the category average last."""
    head = (f"{'category':<14} {'func acc':>9} {'grasp acc':>9} {'error':>7} {'func rec':>9} {'func IoU':>9} "
            f"{'grasp IoU':>9} {'objects':>7}")
    lines = [head, "-" * len(head)]
    keys = ("func_accuracy", "grasp_accuracy", "error_ratio", "func_recall", "func_iou", "grasp_iou")
    for row in results:
        lines.append(f"{row['category']:<14} " + " ".join(f"{100 * row[k]:>8.1f}%" if k != "error_ratio"
                                                       else f"{100 * row[k]:>6.1f}%" for k in keys)
                     + f" {row['object_count']:>7d}")
    if len(results) > 1:
        mean = {k: float(np.mean([r[k] for r in results])) for k in keys}
        lines.append("-" * len(head))
        lines.append(f"{'average':<14} " + " ".join(f"{100 * mean[k]:>8.1f}%" if k != "error_ratio"
                                                    else f"{100 * mean[k]:>6.1f}%" for k in keys)
                     + f" {sum(r['object_count'] for r in results):>7d}")
    lines.append(f"paper (ScaleADFG, average): func acc {100 * PAPER_FUNC_ACCURACY:.1f}%, grasp acc "
                 f"{100 * PAPER_GRASP_ACCURACY:.1f}%; error = functional recall < {MOSTLY_MISSED_RECALL:.0%}")
    return "\n".join(lines)
