"""``execute --sweep``: the measurement — trials on every (object, scale) of some categories, one MCAP log per
(object, scale) in a directory, SR / SR_func per category and per-trial latency (perception, ICP, selection)
aggregated. Resumable: an (object, scale) whose log is complete is read back, not run again.

Units: with a dataset, the first ``objects`` objects of each category that have accepted grasps, at every scale
stored for them; with a model, procedural objects of seeds ``object_seed`` … ``object_seed + objects − 1`` (seeds
the training set did not use are held-out objects) at ``scales`` sizes spread over the category's scale grid (its
ends and evenly between; one: its middle).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from adfg_warp.errors import ConfigError

STAGES = ("perception_s", "icp_s", "selection_s")
"""The per-trial latencies aggregated."""


def units(source, categories: list[str], objects: int, scales: int, object_seed: int) -> list[tuple]:
    """``(category, object name or seed, size [m])`` per (object, scale) of the sweep."""
    from adfg_warp.executor.grasps import DatasetGrasps

    out = []
    if isinstance(source, DatasetGrasps):
        g, o = source.g, source.objects
        acc = g["accepted"].astype(bool)
        for cat in categories:
            have = [i for i, c in enumerate(o["category"]) if c == cat and np.any(acc & (g["object_index"] == i))]
            for i in have[:objects]:
                for size in np.unique(g["object_scale"][acc & (g["object_index"] == i)]):
                    out.append((cat, str(o["name"][i]), float(size)))
        return out
    from adfg_warp.objects.scales import scale_sizes

    for cat in categories:
        sizes = scale_sizes(cat)
        picks = [len(sizes) // 2] if scales == 1 else \
            np.unique(np.round(np.linspace(0, len(sizes) - 1, scales)).astype(int))
        for s in range(object_seed, object_seed + objects):
            out.extend((cat, s, float(sizes[k])) for k in picks)
    return out


def sweep(*, grasps_from: str, log_dir: str, trials: int, cfg: dict, categories: list[str], objects: int = 1,
          scales: int = 3, object_seed: int = 0, seed: int = 0, device: str = "cpu", progress: bool = True) -> dict:
    """Run (or read back) every unit's trials; return the aggregate (per category and in all) and every unit's
    outcomes."""
    from tqdm import tqdm

    from adfg_warp.executor.grasps import DatasetGrasps
    from adfg_warp.executor.mcap_log import read_log
    from adfg_warp.executor.run import execute, grasp_source
    from adfg_warp.objects.categories import CATEGORIES

    bad = sorted(set(categories) - set(CATEGORIES))
    if bad:
        raise ConfigError(f"--category {','.join(bad)}: unknown; categories: {', '.join(CATEGORIES)} or all")
    source = grasp_source(grasps_from, seed=seed, device=device)
    todo = units(source, categories, objects, scales, object_seed)
    if not todo:
        raise ConfigError(f"--grasps-from {grasps_from}: no (object, scale) of {', '.join(categories)} to run")
    root = Path(log_dir)
    root.mkdir(parents=True, exist_ok=True)
    rows = []
    for cat, obj, size in tqdm(todo, desc="execute sweep", unit="unit", disable=not progress):
        name = obj if isinstance(obj, str) else f"{cat}_{obj:07d}"
        path = root / f"{source.spec.name}_{name}@{size:.4f}.mcap"
        done = read_log(path) if path.exists() else None
        if done is None or not _same_run(done, cfg, seed, trials):
            if isinstance(source, DatasetGrasps):
                execute(driver="sim", grasps_from=grasps_from, log_path=str(path), trials=trials, cfg=cfg,
                        object_name=obj, size=size, seed=seed, device=device, source=source)
            else:
                source.object_seed = obj
                execute(driver="sim", grasps_from=grasps_from, log_path=str(path), trials=trials, cfg=cfg,
                        category=cat, size=size, seed=seed, device=device, source=source)
            done = read_log(path)
        outcomes = done.topic("/outcome")  # run now or before: the log is the record
        rows.append({"category": cat, "object": name, "size": size, "log": str(path),
                     "outcomes": [{k: o.get(k) for k in ("trial", "success", "func_success", "reason", *STAGES)}
                                  for o in outcomes]})
    return {"hand": source.spec.name, "grasps_from": str(grasps_from), "trials_per_unit": trials,
            "units": len(rows), **aggregate(rows), "runs": rows}


def _same_run(log, cfg: dict, seed: int, trials: int) -> bool:
    """A complete log of this unit with the same config, seed and trial count (else it is run again)."""
    run = log.metadata.get("run", {})
    return (log.complete and len(log.topic("/outcome")) == trials and run.get("seed") == json.dumps(seed)
            and json.loads(run.get("config", "null")) == json.loads(json.dumps(cfg, default=str)))


def aggregate(rows: list[dict]) -> dict:
    """SR / SR_func per category and in all, failure reasons, and latency (median, max) per stage."""
    def stats(outs):
        n = len(outs)
        return {"trials": n, "sr": sum(o["success"] for o in outs) / n if n else None,
                "sr_func": sum(o["func_success"] for o in outs) / n if n else None,
                "reasons": {r: sum(o["reason"] == r for o in outs) for r in sorted({o["reason"] for o in outs})}}

    every = [o for r in rows for o in r["outcomes"]]
    cats = {c: stats([o for r in rows if r["category"] == c for o in r["outcomes"]])
            for c in dict.fromkeys(r["category"] for r in rows)}
    latency = {}
    for k in STAGES:
        v = [o[k] for o in every if o.get(k) is not None]
        if v:
            latency[k] = {"median": float(np.median(v)), "max": float(np.max(v)), "n": len(v)}
    return {**stats(every), "per_category": cats, "latency": latency}
