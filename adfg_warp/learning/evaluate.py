"""Evaluation of ScaleADFG-Net as in the paper's table: predictions on test objects, the synthesis metrics (d_G,
d_F, d_IP, d_SP and the filters' pass rate), the six-axis test (SR, SR_func) and diversity, per category and scale.

Diversity of an (object, scale) entry's ``K`` predictions: the mean over joints of the standard deviation of each
joint angle [rad] across them, and the mean over axes of the standard deviation of the wrist translation [m];
averaged over entries.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tqdm import tqdm

from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import ConfigError, DatasetError
from adfg_warp.hands.layout import joints, translation
from adfg_warp.learning.checkpoint import load_checkpoint
from adfg_warp.learning.predict import Predictor, Target, dataset_targets, scaled, write_predictions

METRICS = ("sr", "sr_func", "sr_unbounded", "pass_rate", "d_g", "d_f", "d_ip", "d_sp", "diversity_joint_rad",
           "diversity_translation_m")
"""Columns of every row of the evaluation table (SR columns are None when the six-axis test was skipped)."""


def diversity(rec: dict, rows: np.ndarray) -> tuple[float, float]:
    """(joint, translation) diversity of the grasps ``rows``, per entry then averaged (module docstring)."""
    dj, dt = [], []
    for e in np.unique(rec["entry"][rows]):
        sel = rows[rec["entry"][rows] == e]
        if len(sel) > 1:
            dj.append(float(joints(rec["q"][sel]).std(axis=0).mean()))
            dt.append(float(translation(rec["q"][sel]).std(axis=0).mean()))
    return (float(np.mean(dj)) if dj else float("nan")), (float(np.mean(dt)) if dt else float("nan"))


def table_row(rec: dict, rows: np.ndarray) -> dict:
    """The METRICS of grasps ``rows`` (distances: means [m] over the grasps)."""
    dj, dt = diversity(rec, rows)
    validated = "valid_success" in rec
    return {"grasps": int(len(rows)),
            "sr": float(rec["valid_success"][rows].mean()) if validated and len(rows) else None,
            "sr_func": float(rec["valid_func_success"][rows].mean()) if validated and len(rows) else None,
            # SR without the settle bound (the object may move while the fingers close: docs/validation.md)
            "sr_unbounded": float(rec["valid_success_unbounded"][rows].mean()) if validated and len(rows) else None,
            "pass_rate": float(rec["accepted"][rows].mean()) if len(rows) else None,
            **{k: float(np.nanmean(rec[k][rows])) if len(rows) else None for k in ("d_g", "d_f", "d_ip", "d_sp")},
            "diversity_joint_rad": dj, "diversity_translation_m": dt}


def evaluation_targets(path: str, ckpt, *, include_seen: bool, scales: list[float] | None = None) -> list[Target]:
    """Every (object, scale) entry of a test file (or its objects at the given, possibly fractional, scale indices),
    without the checkpoint's training and validation objects unless ``include_seen``."""
    attrs = GraspStore.open(path).attrs()
    ckpt.check_hand(attrs["hand"], attrs["hand_spec"], where=path)
    targets = dataset_targets(path, scales=scales)
    if not targets:
        raise DatasetError(f"{path}: no stored grasps, so no (object, scale) to test at; synthesize the test file with "
                           "--keep-rejected, or give the scales with --scale")
    if not include_seen:
        seen = set(ckpt.split["train"]) | set(ckpt.split["val"])
        targets = [t for t in targets if t.base.name not in seen]
    if not targets:
        raise DatasetError(f"{path}: no objects the model has not seen in training (its split: "
                           f"{len(ckpt.split['train'])} train, {len(ckpt.split['val'])} val objects); evaluate on "
                           "another dataset, or pass --include-seen")
    return targets


def evaluate(model_path: str, tests: list[str], *, grasps: int, seed: int = 0, refine_steps: int = 0,
             device: str = "cpu", include_seen: bool = False, six_axis: dict | None = None, out: str | None = None,
             overwrite: bool = False, batch_size: int = 1024, progress: bool = True,
             scales: list[float] | None = None) -> dict:
    """Predict ``grasps`` per test entry, measure, validate (unless ``six_axis`` is None) → the summary: ``overall``
    and ``table`` (one row per category and scale, METRICS columns)."""
    if out is not None and len(tests) != 1:
        raise ConfigError("--out: give one --test file (one predictions file per test set)")
    ckpt = load_checkpoint(model_path)
    predictor = Predictor(ckpt, device)
    parts, forward_s, total = [], 0.0, 0
    for path in tqdm(tests, desc="evaluate", unit="file", disable=not progress or len(tests) < 2):
        targets = evaluation_targets(path, ckpt, include_seen=include_seen, scales=scales)
        rec, seconds = predictor.records(targets, grasps, seed=seed, refine_steps=refine_steps,
                                         batch_size=batch_size)
        forward_s += seconds
        total += len(rec["q"])
        if six_axis is not None:
            from adfg_warp.validation.six_axis import validate_grasps

            result = validate_grasps(predictor.spec, [scaled(t) for t in targets], rec["q"], rec["entry"],
                                     six_axis, device, grasp_finger=rec["functional_finger"].astype(np.int64))
            rec.update({"validated": np.ones(len(rec["q"]), bool), "valid_success": result.success,
                        "valid_func_success": result.func_success, "valid_displacement": result.displacement,
                        "valid_success_unbounded": result.success_unbounded,
                        "valid_rotation": result.rotation, "valid_func_force": result.func_force})
        if out is not None:
            write_predictions(out, predictor, targets, rec, model_path=model_path, overwrite=overwrite,
                              request={"command": "evaluate", "test": path, "grasps": grasps, "seed": seed,
                                       "refine_steps": refine_steps})
        rec["category"] = np.array([targets[e].base.category for e in rec["entry"]], dtype=object)
        rec["scale"] = np.array([targets[e].scale for e in rec["entry"]], np.float64)
        rec["entry"] = rec["entry"] + sum(len(np.unique(p["entry"])) for p in parts)
        parts.append(rec)
    keys = ["q", "entry", "accepted", "d_g", "d_f", "d_ip", "d_sp", "scale", "object_scale", "category"]
    if six_axis is not None:
        keys += ["valid_success", "valid_func_success", "valid_success_unbounded"]
    rec = {k: np.concatenate([np.asarray(p[k]) for p in parts]) for k in keys}
    table = []
    for cat in sorted(set(rec["category"])):
        for s in sorted(set(rec["scale"][rec["category"] == cat].tolist())):
            rows = np.nonzero((rec["category"] == cat) & (rec["scale"] == s))[0]
            size = float(np.mean(rec["object_scale"][rows]))
            table.append({"category": cat, "scale": s, "size_m": round(size, 5), **table_row(rec, rows)})
    return {"model": str(model_path), "tests": [str(Path(t)) for t in tests], "device": device,
            "grasps_per_entry": grasps, "refine_steps": refine_steps, "validated": six_axis is not None,
            "include_seen": include_seen, "overall": table_row(rec, np.arange(len(rec["q"]))), "table": table,
            "forward_s": round(forward_s, 4),
            "inference_grasps_per_s": round(total / forward_s, 1) if forward_s > 0 else None, "out": out}
