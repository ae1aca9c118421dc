"""What ``synth --ray`` and ``validate --ray`` share: the cluster connection, one Ray task per work unit with the
resources of the device, results taken back in plan order, per-worker timings, and the test-only worker kill.

Ray is optional (``pip install -e ".[ray]"``); it is imported only here and in the task modules beside this one.
"""

from __future__ import annotations

import logging
import os
import socket
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

from adfg_warp.errors import AdfgError, ConfigError

INSTALL_HINT = 'pip install -e ".[ray]"'
"""How to install the optional Ray extra (the one line ``--ray`` prints without it)."""

MAX_RETRIES = 3
"""Times Ray runs a task again after its worker process or node died (an exception in the task is not retried:
it is the same on every attempt)."""

CRASH_ENV = "ADFG_WARP_TEST_CRASH_UNIT"
"""Test only (tests/scaleout, set in the environment of the test's cluster): ``ID:MARKER`` makes the first worker
that finishes unit ``ID`` while the file ``MARKER`` is absent die before it returns (:func:`crash_for_tests`)."""


def require_ray():
    """The ``ray`` module, or a :class:`ConfigError` (exit 2, nothing written) that says how to install it."""
    try:
        import ray
    except ImportError:
        raise ConfigError(f"--ray needs Ray, which is not installed here; install it with: {INSTALL_HINT}") from None
    return ray


@contextmanager
def cluster(address: str):
    """Connected to a Ray cluster for the block: ``address`` as ``ray start`` printed it (``HOST:6379``, ``auto``,
    ``ray://HOST:10001``) or ``""`` for Ray's default (``RAY_ADDRESS``, else a cluster started on this machine,
    else a new local one with this machine's CPUs and GPUs). A connection made here is closed after the block; one
    the process already had (``ray.init`` called before) is used and kept. Yields the ``ray`` module."""
    ray = require_ray()
    opened = not ray.is_initialized()
    if opened:
        # Worker output stays in the cluster's logs (/tmp/ray/session_latest/logs): stdout carries only the
        # command's own result line.
        ray.init(address=address or None, log_to_driver=False, logging_level=logging.WARNING)
    try:
        yield ray
    finally:
        if opened:
            ray.shutdown()


def task_options(device: str) -> dict[str, Any]:
    """Ray options of one work unit's task: one GPU on a CUDA device (Ray sets ``CUDA_VISIBLE_DEVICES``, so the task
    sees it as ``cuda:0``), else one CPU; retried on worker loss."""
    options: dict[str, Any] = {"max_retries": MAX_RETRIES, "retry_exceptions": False}
    if device == "cpu":
        options["num_cpus"] = 1
    else:
        options["num_gpus"] = 1
    return options


def worker_device(device: str) -> str:
    """The device a task uses: ``cpu``, or the one GPU Ray gave it."""
    return "cpu" if device == "cpu" else "cuda:0"


def window(ray, device: str) -> int:
    """Tasks in flight at once: twice the cluster's GPUs (CUDA) or CPUs, so every slot has its next unit queued
    while the driver writes, and results that wait for an earlier unit stay bounded."""
    slots = ray.cluster_resources().get("CPU" if device == "cpu" else "GPU", 1)
    return max(2, 2 * int(slots))


def in_order(ray, submit: Callable[[Any], Any], items: Iterable, size: int) -> Iterator[tuple[Any, Any]]:
    """``(item, value)`` per item, in the order of ``items``: ``submit(item)`` returns the object ref of the item's
    task; at most ``size`` tasks are in flight. An error raised by this project inside a task (e.g. a bad asset)
    is raised here as itself, so the CLI reports it in one line."""
    items = iter(items)
    queue: deque = deque()

    def fill() -> None:
        while len(queue) < size:
            item = next(items, _END)
            if item is _END:
                return
            queue.append((item, submit(item)))

    fill()
    while queue:
        item, ref = queue.popleft()
        fill()
        try:
            value = ray.get(ref)
        except ray.exceptions.RayTaskError as exc:
            if isinstance(exc.cause, AdfgError):
                raise exc.cause from None
            raise
        except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError) as exc:
            raise RuntimeError(f"a work unit lost its worker {MAX_RETRIES + 1} times ({type(exc).__name__}); the "
                               "units already written are kept: run the same command again to resume") from exc
        yield item, value


_END = object()


def worker_info() -> dict[str, Any]:
    """Where a task runs: Ray node and worker ids, host name and process id."""
    import ray

    context = ray.get_runtime_context()
    return {"node_id": context.get_node_id(), "worker_id": context.get_worker_id(), "host": socket.gethostname(),
            "pid": os.getpid()}


def init_worker() -> None:
    """Warp initialised quietly in a worker process, as the CLI does in its own (later calls return at once)."""
    import warp as wp

    from adfg_warp.device import init_warp

    wp.config.log_level = wp.LOG_WARNING
    init_warp()


class Stopwatch:
    """Seconds since it was made (a task's own time on its worker)."""

    def __init__(self):
        self.t0 = time.perf_counter()

    def __call__(self) -> float:
        return time.perf_counter() - self.t0


class WorkerTimes:
    """Per worker: units, grasps and task seconds (the ``ray.workers`` list of the ``--json`` summary)."""

    def __init__(self):
        self._rows: dict[tuple[str, str], dict[str, Any]] = {}

    def add(self, info: dict[str, Any], seconds: float, grasps: int) -> None:
        key = (info["node_id"], info["worker_id"])
        row = self._rows.setdefault(key, {**info, "units": 0, "grasps": 0, "seconds": 0.0})
        row["units"] += 1
        row["grasps"] += int(grasps)
        row["seconds"] += float(seconds)

    def report(self, ray) -> dict[str, Any]:
        """The summary's ``ray`` section: cluster resources and one row per worker that ran a unit."""
        rows = [dict(r, seconds=round(r["seconds"], 3)) for _, r in sorted(self._rows.items())]
        resources = {k: v for k, v in ray.cluster_resources().items() if k in ("CPU", "GPU")}
        return {"resources": resources, "nodes": len({r["node_id"] for r in rows}), "workers": rows}


def crash_for_tests(unit_id: int) -> None:
    """Test only: with ``ADFG_WARP_TEST_CRASH_UNIT=ID:MARKER`` in the worker's environment and no file ``MARKER``,
    the worker that finishes unit ``ID`` creates ``MARKER`` and ends its process at once (``os._exit``), as a worker
    lost mid-unit does; the retry finds the marker and returns. Unset (every real run), this does nothing."""
    spec = os.environ.get(CRASH_ENV)
    if not spec:
        return
    target, marker = spec.split(":", 1)
    if int(target) == unit_id and not os.path.exists(marker):
        with open(marker, "w") as fh:
            fh.write(f"{os.getpid()}\n")
        os._exit(1)
