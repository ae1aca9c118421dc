"""CLI sub-command ``adfg-warp validate DATA.h5``: run the six-axis test on a dataset's grasps, write results back."""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.hands.spec import HandSpec
    from adfg_warp.objects.asset import ObjectAsset


def selected_rows(g: dict, *, limit: int | None = None, all_grasps: bool = False,
                  select: str | None = None) -> np.ndarray:
    """Rows a validate command covers: accepted ones (all with ``all_grasps``; those ``select`` picks, in
    ``dataset export --select``'s grammar, when given), the first ``limit`` of them when given."""
    if select is not None:
        from adfg_warp.usd.grasp_stage import select_rows

        rows = select_rows(select, g)
    else:
        rows = np.arange(len(g["accepted"])) if all_grasps else np.nonzero(g["accepted"])[0]
    return rows if limit is None else rows[: max(0, int(limit))]


def read_flags(path: str) -> dict[str, np.ndarray]:
    """The flags ``--select`` reads (``accepted``, ``validated``, ``valid_success``), without the writer lock."""
    from adfg_warp.dataset.store import GraspStore

    return GraspStore.open(path).read_grasps(["accepted", "validated", "valid_success"])


class ValidationInputs(NamedTuple):
    """What :func:`~adfg_warp.validation.six_axis.validate_grasps` needs, read from an HDF5 grasp store."""

    spec: HandSpec
    """The dataset's hand (its stored ``hand_spec``)."""
    assets: list[ObjectAsset]
    """One asset per distinct (stored object, scale factor) pair: the stored mesh scaled by ``scale_factor`` [m]."""
    q: np.ndarray
    """Grasp parameters, [B, 9 + dof] (``hands.layout``)."""
    grasp_object: np.ndarray
    """Index into ``assets`` per grasp, [B] int64."""
    grasp_finger: np.ndarray
    """Functional finger per grasp (−1: unknown), [B] int64."""
    rows: np.ndarray
    """The grasps' rows in ``/grasps``, [B]."""
    store: GraspStore
    """The open store (results are written back through it)."""


def load_validation_inputs(path: str, *, limit: int | None = None, all_grasps: bool = False,
                           skip_validated: bool = False, rows: np.ndarray | None = None,
                           write: bool = True) -> ValidationInputs:
    """Read the :class:`ValidationInputs` of the grasps of an HDF5 grasp store that a validate command covers: only
    accepted grasps unless ``all_grasps``; the first ``limit`` of them when given; of those, only the ones not yet
    validated when ``skip_validated`` (so the same command resumes where it stopped). ``rows`` (dataset rows) replaces
    that choice when given. ``write``: hold the writer lock (``False`` for a read-only recording).
    """
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.errors import DatasetError
    from adfg_warp.hands.spec import spec_from_attrs
    from adfg_warp.objects.asset import ObjectAsset

    store = GraspStore.open(path, write=write)  # the writer lock now: a second validate stops before any work
    attrs = store.attrs()
    if "hand_spec" not in attrs:
        raise DatasetError(f"{path}: attribute hand_spec missing; the file was not written by `adfg-warp synth`")
    spec = spec_from_attrs(attrs, path)
    g = store.read_grasps(["q", "object_index", "scale_factor", "functional_finger", "accepted", "validated"])
    rows = selected_rows(g, limit=limit, all_grasps=all_grasps) if rows is None else np.asarray(rows, np.int64)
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
    return ValidationInputs(spec, assets, g["q"][rows], grasp_object, g["functional_finger"][rows].astype(np.int64),
                            rows, store)


class _Ticks:
    """``progress(grasps, phase)`` for a worker process: sums the shares and sends them to ``queue`` at most every
    ``every`` seconds (a queue put per simulation step would cost more than the step on a GPU)."""

    def __init__(self, queue, every: float = 0.5):
        self.queue, self.every, self.share, self.last = queue, every, 0.0, time.perf_counter()

    def __call__(self, grasps: float, phase: str = "") -> None:
        self.share += grasps
        if time.perf_counter() - self.last >= self.every:
            self.flush()

    def flush(self) -> None:
        if self.share:
            self.queue.put(self.share)
        self.share, self.last = 0.0, time.perf_counter()


def _validate_batch(spec, assets, q, obj, finger, cfg, device, ticks=None):
    """One batch in a worker process: ``(SixAxisResult, stage seconds)`` (module level so it can be pickled);
    progress goes to the ``ticks`` queue when given."""
    import warp as wp

    from adfg_warp.timing import StageTimes
    from adfg_warp.validation.six_axis import validate_grasps

    wp.config.log_level = wp.LOG_WARNING
    times = StageTimes(device)
    progress = _Ticks(ticks) if ticks is not None else None
    result = validate_grasps(spec, assets, q, obj, cfg, device, grasp_finger=finger, times=times, progress=progress)
    if progress is not None:
        progress.flush()
    return result, times.seconds


class _Progress:
    """The validate bar on stderr: moves after every simulation step (``step``, fractional grasps; tqdm redraws at
    most every 0.1 s), shows the grasps whose results are stored (``done``) and, in one process, the simulation and
    phase it is in (``batch 2/4: +y``)."""

    def __init__(self, total: int, *, disable: bool, batches: int, desc: str = "validate"):
        from tqdm import tqdm

        self.total, self.stored, self.batches, self.batch, self.phase = total, 0, batches, 0, ""
        self.bar = tqdm(total=total, desc=desc, disable=disable, file=sys.stderr,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| {postfix} [{elapsed}<{remaining}]")
        self._postfix(refresh=False)

    def _postfix(self, refresh: bool = True) -> None:
        where = f", batch {self.batch}/{self.batches}: {self.phase}" if self.phase else ""
        self.bar.set_postfix_str(f"{self.stored}/{self.total} grasps done{where}", refresh=refresh)

    def step(self, grasps: float, phase: str = "") -> None:
        if phase != self.phase:
            self.batch += phase == "build"
            self.phase = phase
            self._postfix(refresh=phase == "build")  # a build is long and moves nothing: say so at once
        self.bar.update(min(grasps, self.total - self.bar.n))

    def done(self, count: int) -> None:
        self.stored += count
        self.bar.n = max(self.bar.n, self.stored)
        self._postfix()

    def close(self) -> None:
        self.bar.close()


def _validate(args: argparse.Namespace) -> dict:
    # Anything a library prints on stdout (Newton logs "USD output saved" there) goes to stderr: stdout carries
    # only this command's own result line (the JSON summary with --json).
    with contextlib.redirect_stdout(sys.stderr):
        summary, message = _run_validate(args)
    if message:
        print(message)
    return summary


def _run_validate(args: argparse.Namespace) -> tuple[dict[str, Any], str | None]:
    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.errors import ConfigError
    from adfg_warp.timing import StageTimes
    from adfg_warp.validation.record import check_one_batch, recorder_for
    from adfg_warp.validation.six_axis import SixAxisConfig, simulation_batches, validate_grasps

    device = resolve_device(args.device)
    overrides = list(args.overrides or [])
    if args.collider is not None:  # the flag is six_axis.collider, applied after --set
        overrides.append(f"six_axis.collider={args.collider}")
    cfg_all = load_stage_config("validation", args.config, overrides)
    cfg = SixAxisConfig.from_dict(cfg_all.get("six_axis"))
    workers = int(args.workers)
    if workers < 1:
        raise ConfigError(f"--workers {workers}: need at least 1")
    if workers > 1 and device != "cpu":
        raise ConfigError(f"--workers {workers}: parallel processes are for the CPU device; on {device} one process "
                          "simulates a whole batch at once")
    if workers > 1 and args.record:
        raise ConfigError("--record needs --workers 1 (the recorded batch is simulated in this process)")
    if args.ray is not None:
        if workers > 1 or args.record:
            raise ConfigError("--ray simulates the batches on the cluster: leave out --workers and --record")
        from adfg_warp.scaleout.ray_runner import require_ray

        require_ray()  # before the file is opened for writing
    if args.select is not None and args.all:
        raise ConfigError("--select and --all: give one (--select 0: picks every row)")
    flags = read_flags(args.file)  # before the writer lock: a bad --select stops with the file untouched
    chosen = selected_rows(flags, limit=args.limit, all_grasps=args.all, select=args.select)
    todo = chosen if args.redo else chosen[~flags["validated"][chosen].astype(bool)]
    already = len(chosen) - len(todo)
    # What is simulated: the grasps without results (all chosen ones with --redo). --record --select records the
    # chosen grasps, validated or not, in one simulation; --record when every chosen grasp has results simulates the
    # first batch of them for the recording only. Results are written for the grasps without results only: a
    # recording never changes stored verdicts (unless --redo asks to validate them again).
    record_select = bool(args.record) and args.select is not None
    record_only = bool(args.record) and not record_select and len(todo) == 0 and already > 0
    if record_select:
        if len(chosen) == 0:
            raise ConfigError(f"{args.file}: --select {args.select} picks no grasp to record")
        check_one_batch(len(chosen), cfg, device)
    inputs = load_validation_inputs(args.file, rows=chosen if record_select or record_only else todo)
    batches = simulation_batches(inputs.grasp_object, cfg, device)
    if record_only:
        first = batches[0]
        inputs = inputs._replace(q=inputs.q[first], grasp_object=inputs.grasp_object[first],
                                 grasp_finger=inputs.grasp_finger[first], rows=inputs.rows[first])
        batches = [np.arange(len(first))]
    store, rows = inputs.store, inputs.rows
    stored = np.isin(rows, todo)  # per simulated grasp: its result is written
    t0 = time.perf_counter()
    times = StageTimes(device)
    recorder = None
    if args.record and len(rows):
        recorder = recorder_for(args.record, inputs.spec, inputs.assets, inputs.grasp_object[batches[0]],
                                rows[batches[0]], fps=int(cfg_all["record"]["fps"]), dt=cfg.dt)
    # One simulation batch at a time (validate_grasps's batches), each written back at once: an
    # interrupted run keeps its finished batches and the same command continues with the rest. With --workers N
    # (CPU) N processes simulate batches side by side; a grasp's result does not depend on its batch, so the
    # results are the same as with one process.
    counts = {"success": 0, "func_success": 0, "overflow": 0, "success_unbounded": 0}
    bar = _Progress(len(rows), disable=args.json, batches=len(batches),
                    desc="record" if record_only else "validate")

    in_file = set(store.read_grasps(rows=slice(0, 0)))  # a file written before issue 15 lacks the settle fields

    def write(idx, result) -> None:
        keep = stored[idx]
        if keep.any():
            fields = result.dataset_fields()
            store.update_grasps(rows[idx[keep]], {k: v[keep] for k, v in fields.items() if k in in_file})
            counts["success"] += int(result.success[keep].sum())
            counts["func_success"] += int(result.func_success[keep].sum())
            counts["success_unbounded"] += int(result.success_unbounded[keep].sum())
            counts["overflow"] += int(result.contact_overflow[keep].sum())
        bar.done(len(idx))

    ray_report = None
    try:
        if args.ray is not None:  # each batch a Ray task; written here in batch order (docs/scale-out.md)
            from adfg_warp.scaleout.validate import validate_on_ray

            ray_report = validate_on_ray(args.ray, inputs, batches, cfg, device, times, write)
        elif workers == 1:  # one call: the hand and each object are prepared once, not per batch
            result = validate_grasps(inputs.spec, inputs.assets, inputs.q, inputs.grasp_object, cfg, device,
                                     grasp_finger=inputs.grasp_finger, recorder=recorder, times=times,
                                     on_batch=lambda idx, result: write(idx, result.take(idx)), progress=bar.step)
        else:
            _run_workers(inputs, batches, cfg, device, workers, times, write, bar)
    finally:
        bar.close()
    success, func_success, overflow = counts["success"], counts["func_success"], counts["overflow"]
    if recorder is not None:
        recorder.close(result.success[batches[0]], result.func_success[batches[0]])
    seconds = time.perf_counter() - t0
    n = len(todo)
    summary = {"file": args.file, "validated": n, "already_validated": already, "success": success,
               "func_success": func_success, "sr": success / n if n else None,
               "sr_func": func_success / n if n else None,
               "sr_unbounded": counts["success_unbounded"] / n if n else None,  # without the settle bound
               "seconds": round(seconds, 3), "grasps_per_s": round(n / seconds, 4) if n and seconds > 0 else None,
               "timings_s": times.rounded(), "objects": len(inputs.assets),
               "contact_overflow": overflow,
               "device": device, "record": args.record, "recorded_frames": recorder.frames if recorder else 0,
               "recorded_grasps": len(batches[0]) if recorder and batches else 0,
               "recorded_rows": [int(r) for r in rows[batches[0]]] if recorder and batches else []}
    if ray_report is not None:
        summary["ray"] = ray_report
    if summary["contact_overflow"]:
        if cfg.collider == "sdf":
            cause = (f"the solver's constraint rows per world were full); their results are less reliable: rerun "
                     f"with a larger --set six_axis.njmax=N (now {cfg.njmax})")
        else:
            cause = ("Newton's triangle-pair buffer was full); their results are less reliable: rerun with a larger "
                     f"--set six_axis.triangle_pairs_per_world=N (now {cfg.triangle_pairs_per_world})")
        print(f"adfg-warp validate: warning: {summary['contact_overflow']} of {n} grasps were simulated in batches "
              f"that dropped contacts ({cause}", file=sys.stderr)
    message = None
    if not args.json:
        message = (f"{args.file}: validated {n} grasps on {device} in {seconds:.1f} s; SR {summary['sr']}, "
                   f"SR_func {summary['sr_func']} (SR without the settle bound {summary['sr_unbounded']})")
        if record_only:
            message += (f"; every grasp had results, so {summary['recorded_grasps']} of them were simulated again "
                        f"for {args.record} (stored results unchanged)")
        elif record_select:
            message += (f"; recorded rows {summary['recorded_rows']} to {args.record}"
                        + (f" ({already} had results: those are unchanged)" if already else ""))
    return summary, message


def _run_workers(inputs: ValidationInputs, batches, cfg, device: str, workers: int, times, write, bar) -> None:
    """``--workers N``: the batches in N spawned processes; ``write(idx, result)`` as each finishes, the bar fed
    from the workers' progress queue meanwhile."""
    import multiprocessing
    import queue as queue_module
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    context = multiprocessing.get_context("spawn")
    with context.Manager() as manager, ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        ticks = manager.Queue()
        obj = inputs.grasp_object
        jobs = {}
        for idx in batches:
            used = np.unique(obj[idx])
            jobs[pool.submit(_validate_batch, inputs.spec, [inputs.assets[o] for o in used], inputs.q[idx],
                             np.searchsorted(used, obj[idx]), inputs.grasp_finger[idx], cfg, device, ticks)] = idx
        pending = set(jobs)
        while pending:
            finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            with contextlib.suppress(queue_module.Empty):
                while True:
                    bar.step(ticks.get_nowait())
            for job in finished:
                result, seconds = job.result()
                times.add(seconds)
                write(jobs[job], result)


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
    p.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help="simulate the batches as tasks on a Ray cluster (after FILE; ADDRESS as `ray start` printed "
                        "it, default: Ray's own lookup); this process writes FILE (docs/scale-out.md)")
    p.add_argument("--collider", default=None, metavar="mesh|sdf",
                   help="contact model (six_axis.collider): mesh (Newton's triangle contacts, the reference and the "
                        "default) or sdf (hand-primitive samples against the object's signed distance; faster)")
    p.add_argument("--select", default=None, metavar="ROWS",
                   help="grasp rows to cover, as in `dataset export --select` (0:10,42 and/or accepted, validated, "
                        "success; default: accepted); with --record: the grasps to record, validated or not")
    p.add_argument("--record", default=None, metavar="RUN.usda",
                   help="write a simulation as a time-sampled USD stage (usdview plays it): the --select grasps, else "
                        "the first batch; stored results are written only for grasps that had none (or --redo)")
    p.set_defaults(handler=_validate)
