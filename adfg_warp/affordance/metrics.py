"""Affordance accuracy as ScaleADFG defines it: |P̂ ∩ P_gt| / |P̂| per part, plus recall, IoU and the error ratio."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adfg_warp.objects.asset import PartLabel

MOSTLY_MISSED_RECALL = 0.5
"""An object counts as an *error* when less than this fraction of its true functional points is predicted
functional (the functional part was "mostly missed")."""


@dataclass(frozen=True)
class PartScores:
    """Scores of one part on one object."""

    accuracy: float
    """|P̂ ∩ P_gt| / |P̂| (the paper's accuracy, i.e. precision); 0 when nothing was predicted for the part."""
    recall: float
    """|P̂ ∩ P_gt| / |P_gt|; 1 when the part is absent from the ground truth."""
    iou: float
    """|P̂ ∩ P_gt| / |P̂ ∪ P_gt|."""


def part_scores(predicted: np.ndarray, truth: np.ndarray, label: int) -> PartScores:
    """Scores of part ``label`` from per-point labels ``predicted`` and ``truth`` (both [N])."""
    pred = np.asarray(predicted) == label
    gt = np.asarray(truth) == label
    inter = float(np.count_nonzero(pred & gt))
    n_pred, n_gt, n_union = np.count_nonzero(pred), np.count_nonzero(gt), np.count_nonzero(pred | gt)
    return PartScores(accuracy=inter / n_pred if n_pred else 0.0,
                      recall=inter / n_gt if n_gt else 1.0,
                      iou=inter / n_union if n_union else 1.0)


def object_scores(predicted: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """Functional and grasping scores of one object, and whether it is an error (functional recall < 0.5).

    An object whose samples hold no true functional point (a part too small for the sampling density) gets NaN
    functional scores and is left out of the functional means; sample more points to include it.
    """
    func = part_scores(predicted, truth, int(PartLabel.FUNCTIONAL))
    if not np.any(np.asarray(truth) == PartLabel.FUNCTIONAL):
        func = PartScores(accuracy=float("nan"), recall=float("nan"), iou=float("nan"))
    grasp = part_scores(predicted, truth, int(PartLabel.GRASP))
    return {"func_accuracy": func.accuracy, "func_recall": func.recall, "func_iou": func.iou,
            "grasp_accuracy": grasp.accuracy, "grasp_recall": grasp.recall, "grasp_iou": grasp.iou,
            "error": float(func.recall < MOSTLY_MISSED_RECALL) if np.isfinite(func.recall) else float("nan")}


def summarize(rows: list[dict[str, float]]) -> dict[str, float]:
    """Mean of every score over objects (NaN entries left out); ``error`` becomes ``error_ratio``."""
    if not rows:
        return {}
    out = {}
    for key in rows[0]:
        values = np.array([row[key] for row in rows], dtype=np.float64)
        out[key] = float(np.mean(values[np.isfinite(values)])) if np.isfinite(values).any() else float("nan")
    out["error_ratio"] = out.pop("error")
    out["object_count"] = len(rows)
    out["func_object_count"] = int(sum(np.isfinite(row["func_recall"]) for row in rows))
    return out
