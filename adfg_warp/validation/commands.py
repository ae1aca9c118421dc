"""CLI sub-command ``adfg-warp validate DATA.h5``: run the six-axis test on a dataset's grasps, write results back."""

from __future__ import annotations

import argparse
import time

import numpy as np


def selected_rows(g: dict, *, limit: int | None = None, all_grasps: bool = False) -> np.ndarray:
    """Rows a validate command covers: accepted ones (all with ``all_grasps``), the first ``limit`` when given."""
    rows = np.arange(len(g["accepted"])) if all_grasps else np.nonzero(g["accepted"])[0]
    return rows if limit is None else rows[: max(0, int(limit))]


def load_validation_inputs(path: str, *, limit: int | None = None, all_grasps: bool = False,
                           skip_validated: bool = False):
    """Read what :func:`~adfg_warp.validation.six_axis.validate_grasps` needs from an HDF5 grasp store.

    Returns ``(spec, assets, q [B, 9+dof], grasp_object [B], grasp_finger [B], rows [B], store)``: one asset per
    distinct (stored object, scale factor) pair, the stored mesh scaled by the grasp's ``scale_factor``. Only
    accepted grasps unless ``all_grasps``; the first ``limit`` of them when given; of those, only the ones not yet
    validated when ``skip_validated`` (so the same command resumes where it stopped).
    """
    import yaml

    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.errors import DatasetError
    from adfg_warp.hands.spec import spec_from_dict
    from adfg_warp.objects.asset import ObjectAsset

    store = GraspStore.open(path)
    attrs = store.attrs()
    if "hand_spec" not in attrs:
        raise DatasetError(f"{path}: attribute hand_spec missing; the file was not written by `adfg-warp synth`")
    spec = spec_from_dict(yaml.safe_load(attrs["hand_spec"]), source=f"{path}:/hand_spec")
    g = store.read_grasps(["q", "object_index", "scale_factor", "functional_finger", "accepted", "validated"])
    rows = selected_rows(g, limit=limit, all_grasps=all_grasps)
    if skip_validated:
        rows = rows[~g["validated"][rows].astype(bool)]
    objects = store.read_objects()
    keys = sorted({(int(g["object_index"][r]), float(g["scale_factor"][r])) for r in rows})
    key_index = {k: i for i, k in enumerate(keys)}
    assets = []
    for o, factor in keys:
        vertices, faces, labels = store.object_mesh(o)
        if factor <= 0:
            raise DatasetError(f"{path}: /grasps/scale_factor is {factor} for object {o}; expected > 0")
        assets.append(ObjectAsset(name=str(objects["name"][o]), category=str(objects["category"][o]),
                                  vertices=np.asarray(vertices, dtype=np.float64) * factor,
                                  faces=np.asarray(faces, dtype=np.int64), face_labels=np.asarray(labels, np.int8)))
    grasp_object = np.array([key_index[(int(g["object_index"][r]), float(g["scale_factor"][r]))] for r in rows],
                            dtype=np.int64)
    return (spec, assets, g["q"][rows], grasp_object, g["functional_finger"][rows].astype(np.int64), rows, store)


def _validate_batch(spec, assets, q, obj, finger, cfg, device):
    """One batch in a worker process: ``(SixAxisResult, stage seconds)`` (module level so it can be pickled)."""
    import warp as wp

    from adfg_warp.timing import StageTimes
    from adfg_warp.validation.six_axis import validate_grasps

    wp.config.log_level = wp.LOG_WARNING
    times = StageTimes(device)
    result = validate_grasps(spec, assets, q, obj, cfg, device, grasp_finger=finger, times=times)
    return result, times.seconds


def _validate(args: argparse.Namespace) -> dict:
    from tqdm import tqdm

    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.errors import ConfigError
    from adfg_warp.timing import StageTimes
    from adfg_warp.validation.record import UsdRecorder
    from adfg_warp.validation.six_axis import SixAxisConfig, simulation_batches, validate_grasps

    device = resolve_device(args.device)
    cfg_all = load_stage_config("validation", args.config, args.overrides)
    cfg = SixAxisConfig.from_dict(cfg_all.get("six_axis"))
    workers = int(args.workers)
    if workers < 1:
        raise ConfigError(f"--workers {workers}: need at least 1")
    if workers > 1 and device != "cpu":
        raise ConfigError(f"--workers {workers}: parallel processes are for the CPU device; on {device} one process "
                          "simulates a whole batch at once")
    if workers > 1 and args.record:
        raise ConfigError("--record needs --workers 1 (the recorded batch is simulated in this process)")
    spec, assets, q, obj, finger, rows, store = load_validation_inputs(args.file, limit=args.limit,
                                                                       all_grasps=args.all, skip_validated=not args.redo)
    flags = store.read_grasps(["accepted", "validated"])
    chosen = selected_rows(flags, limit=args.limit, all_grasps=args.all)
    already = 0 if args.redo else len(chosen) - len(rows)
    t0 = time.perf_counter()
    times = StageTimes(device)
    recorder = None
    if args.record:
        recorder = UsdRecorder(args.record, fps=int(cfg_all.get("record", {}).get("fps", 60)), dt=cfg.dt)
    # One simulation batch at a time (validate_grasps's batches), each written back at once: an
    # interrupted run keeps its finished batches and the same command continues with the rest. With --workers N
    # (CPU) N processes simulate batches side by side; a grasp's result does not depend on its batch, so the
    # results are the same as with one process.
    counts = {"success": 0, "func_success": 0, "overflow": 0}

    def write(idx, result) -> None:
        store.update_grasps(rows[idx], {
            "validated": np.ones(len(idx), dtype=bool), "valid_success": result.success,
            "valid_func_success": result.func_success, "valid_displacement": result.displacement,
            "valid_rotation": result.rotation, "valid_func_force": result.func_force})
        counts["success"] += int(result.success.sum())
        counts["func_success"] += int(result.func_success.sum())
        counts["overflow"] += int(result.contact_overflow.sum())
        bar.update(len(idx))

    with tqdm(total=len(rows), desc="validate", unit="grasp", disable=args.json) as bar:
        if workers == 1:  # one call: the hand and each object are prepared once, not per batch
            validate_grasps(spec, assets, q, obj, cfg, device, grasp_finger=finger, recorder=recorder, times=times,
                            on_batch=lambda idx, result: write(idx, result.take(idx)))
        else:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
                jobs = {}
                for idx in simulation_batches(obj, cfg, device):
                    used = np.unique(obj[idx])
                    jobs[pool.submit(_validate_batch, spec, [assets[o] for o in used], q[idx],
                                     np.searchsorted(used, obj[idx]), finger[idx], cfg, device)] = idx
                for job in as_completed(jobs):
                    result, seconds = job.result()
                    times.add(seconds)
                    write(jobs[job], result)
    success, func_success, overflow = counts["success"], counts["func_success"], counts["overflow"]
    if recorder is not None:
        recorder.close()
    seconds = time.perf_counter() - t0
    n = len(rows)
    summary = {"file": args.file, "validated": n, "already_validated": already, "success": success,
               "func_success": func_success, "sr": success / n if n else None,
               "sr_func": func_success / n if n else None,
               "seconds": round(seconds, 3), "grasps_per_s": round(n / seconds, 4) if n and seconds > 0 else None,
               "timings_s": times.rounded(), "objects": len(assets),
               "contact_overflow": overflow,
               "device": device, "record": args.record, "recorded_frames": recorder.frames if recorder else 0}
    if summary["contact_overflow"]:
        import sys

        print(f"adfg-warp validate: warning: {summary['contact_overflow']} of {n} grasps were simulated in batches "
              "that dropped contacts (Newton's triangle-pair buffer was full); their results are less reliable: "
              "rerun with a larger --set six_axis.triangle_pairs_per_world=N (now "
              f"{cfg.triangle_pairs_per_world})", file=sys.stderr)
    if not args.json:
        print(f"{args.file}: validated {n} grasps on {device} in {seconds:.1f} s; SR {summary['sr']}, "
              f"SR_func {summary['sr_func']}")
    return summary


def register(subparsers, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser("validate", parents=[common],
                              help="six-axis force test of a dataset's grasps in Newton; writes valid_* fields")
    p.add_argument("file", help="HDF5 dataset written by `adfg-warp synth`")
    p.add_argument("--limit", type=int, default=None, metavar="N", help="validate only the first N grasps")
    p.add_argument("--all", action="store_true", help="validate rejected grasps too (default: accepted only)")
    p.add_argument("--redo", action="store_true",
                   help="validate grasps that already have results again (default: skip them, i.e. resume)")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="CPU only: simulate batches in N processes side by side (same results; one per core)")
    p.add_argument("--record", default=None, metavar="RUN.usd",
                   help="write the simulation of the first batch as a time-sampled USD stage (usdview can play it)")
    p.set_defaults(handler=_validate)
