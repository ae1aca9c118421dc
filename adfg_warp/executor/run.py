"""``execute``: build the driver, the grasp source and the log, run the trials, summarise; Ctrl-C stops the driver
and still closes a valid log."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import numpy as np

from adfg_warp.dataset.store import _git_rev
from adfg_warp.errors import AdfgError, ConfigError
from adfg_warp.executor.mcap_log import RunLog
from adfg_warp.executor.pipeline import Executor
from adfg_warp.executor.safety import Refusal


def grasp_source(path: str, *, seed: int = 0, device: str = "cpu"):
    from adfg_warp.executor.grasps import DatasetGrasps, ModelGrasps

    p = Path(path)
    if p.suffix in (".h5", ".hdf5"):
        return DatasetGrasps(p)
    if p.suffix == ".pt":
        return ModelGrasps(p, seed=seed, object_seed=seed, device=device)
    raise ConfigError(f"--grasps-from {path}: expected a dataset (.h5) or a model (.pt)")


def execute(*, driver: str, grasps_from: str, log_path: str, trials: int, cfg: dict, category: str | None = None,
            object_name: str | None = None, size: float | None = None, seed: int = 0, device: str = "cpu",
            source=None) -> dict:
    """Run ``trials`` trials; return the JSON summary (SR, SR_func, per-trial outcomes, latency). ``source``: the
    grasp source already opened from ``grasps_from`` (a sweep reuses one)."""
    source = grasp_source(grasps_from, seed=seed, device=device) if source is None else source
    cand = source.candidates(category, object_name, size)
    replay = driver.startswith("replay:")
    if replay:
        from adfg_warp.executor.replay_driver import ReplayDriver

        drv = ReplayDriver(driver.split(":", 1)[1])
        trials = min(trials, len(drv.trials))
    elif driver == "sim":
        from adfg_warp.executor.sim_driver import SimDriver

        drv = SimDriver(source.spec, cand.asset, cfg["sim"], seed=seed, device=device)
    else:
        raise ConfigError(f"--driver {driver}: expected sim or replay:RUN.mcap")
    log = RunLog(log_path)
    log.metadata("run", {
        "git_rev": _git_rev() or "unknown", "config": cfg, "driver": driver, "grasps_from": str(grasps_from),
        "grasp_source_sha256": source.digest(), "candidates": cand.source, "hand": source.spec.name,
        "object": cand.asset.name, "seed": seed, "trials": trials,
        "table_height": drv.table_height, "pedestal": getattr(drv, "pedestal", None),
        "support": getattr(drv, "support", None),
        "arm_limits": {"lower": drv.arm_limits.lower.tolist(), "upper": drv.arm_limits.upper.tolist(),
                       "velocity": drv.arm_limits.velocity.tolist(), "names": list(drv.arm_limits.names)},
        "hand_lower": np.asarray(drv.hand_lower).tolist(), "hand_upper": np.asarray(drv.hand_upper).tolist(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
    ex = Executor(drv, cand, source.spec, cfg, log, device=device, perceive_only=replay)
    results = []
    previous = signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # SIGTERM stops as Ctrl-C does
    try:
        for k in range(trials):
            try:
                results.append(ex.trial(k))
            except (Refusal, TimeoutError) as exc:
                drv.stop()
                log.log(drv.now(), "error", f"refused: trial {k}: {exc}" if isinstance(exc, TimeoutError) else
                        f"{exc} (trial {k})")
                from adfg_warp.executor.pipeline import TrialResult

                results.append(ex._outcome(TrialResult(k, False, False, f"refused: {exc}")))
    except KeyboardInterrupt:
        drv.stop()
        log.log(drv.now(), "warning", "interrupted: driver stopped")
        log.close()
        raise
    except AdfgError:
        drv.stop()
        log.close()
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
    log.close()
    done = [r for r in results if r.reason != "perception only"]
    out = {"log": str(log_path), "driver": driver, "trials": len(results), "object": cand.asset.name,
           "candidates": cand.source,
           "sr": float(np.mean([r.success for r in done])) if done else None,
           "sr_func": float(np.mean([r.func_success for r in done])) if done else None,
           "outcomes": [{"trial": r.trial, "success": r.success, "func_success": r.func_success, "reason": r.reason,
                         "func_force": round(r.func_force, 4),
                         "icp": None if r.icp is None else {"fitness": r.icp.fitness, "residual": r.icp.residual},
                         **{k: round(v, 4) for k, v in r.timings.items()}} for r in results]}
    return json.loads(json.dumps(out))
