"""Dataset statistics (``dataset stats``). The exports other tools read live in ``adfg_warp/interop/``."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from adfg_warp.dataset.store import REJECT_REASONS, GraspStore


def dataset_stats(path: str | Path) -> dict:
    """Counts per (hand, category, scale index), pass rate per filter, metric means, validation success rates.

    Filter pass rates are over every grasp synthesized (``basis: "synthesized"``, from the per-unit counts the
    writer stored, rejected grasps included even when they were not kept); a file without those counts gives them
    over its stored rows (``basis: "stored rows"``), which without ``--keep-rejected`` are the accepted ones only.
    """
    store = GraspStore.open(path)
    attrs = store.attrs()
    objects = store.read_objects()
    g = store.read_grasps(["object_index", "scale_index", "accepted", "reject_mask", "d_g", "d_f", "d_ip", "d_sp",
                           "validated", "valid_success", "valid_func_success"])
    counts = store.read_progress()["synthesized"]
    total = len(g["accepted"])
    hand = str(attrs.get("hand", "?"))
    categories = objects["category"][g["object_index"]] if total else np.array([], dtype=object)
    cells: dict[str, dict] = defaultdict(lambda: {"grasps": 0, "accepted": 0, "validated": 0, "success": 0,
                                                  "func_success": 0})
    for cat, scale, acc, val, ok, fok in zip(categories, g["scale_index"], g["accepted"], g["validated"],
                                            g["valid_success"], g["valid_func_success"]):
        cell = cells[f"{hand}/{cat}/scale{int(scale):02d}"]
        cell["grasps"] += 1
        cell["accepted"] += int(acc)
        cell["validated"] += int(val)
        cell["success"] += int(val and ok)
        cell["func_success"] += int(val and fok)
    for cell in cells.values():
        cell["sr"] = cell["success"] / cell["validated"] if cell["validated"] else None
        cell["sr_func"] = cell["func_success"] / cell["validated"] if cell["validated"] else None
    known = len(counts) > 0 and bool(np.all(counts[:, 0] >= 0))
    basis = "synthesized" if known else "stored rows"
    synthesized = int(counts[:, 0].sum()) if known else total
    filters = {}
    for bit, name in enumerate(REJECT_REASONS):
        failed = int(counts[:, 2 + bit].sum()) if known else int(np.count_nonzero(g["reject_mask"] & (1 << bit)))
        filters[name] = {"failed": failed, "pass_rate": (1.0 - failed / synthesized) if synthesized else None}
    accepted = g["accepted"].astype(bool)
    means = {}
    for name in ("d_g", "d_f", "d_ip", "d_sp"):
        values = g[name][np.isfinite(g[name])]
        acc_values = g[name][accepted & np.isfinite(g[name])]
        means[name] = {"mean_all": float(values.mean()) if len(values) else None,
                       "mean_accepted": float(acc_values.mean()) if len(acc_values) else None}
    validated = g["validated"].astype(bool)
    synth_accepted = int(counts[:, 1].sum()) if known else int(accepted.sum())
    return {
        "file": str(path), "hand": hand, "complete": bool(attrs.get("complete", False)), "grasps": total,
        "accepted": int(accepted.sum()), "objects": len(objects["name"]), "filters": filters, "metrics": means,
        "filter_basis": basis, "synthesized": synthesized, "synthesized_accepted": synth_accepted,
        "pass_rate": synth_accepted / synthesized if synthesized else None,
        "validated": int(validated.sum()),
        "sr": float(g["valid_success"][validated].mean()) if validated.any() else None,
        "sr_func": float(g["valid_func_success"][validated].mean()) if validated.any() else None,
        "cells": dict(sorted(cells.items())),
    }
