"""``adfg-warp validate FILE --ray``: each simulation batch a Ray task; this process (the driver) writes the results.

The batches are the ones ``validate --workers`` gives its processes (:func:`simulation_batches`), and each task
runs the same ``_validate_batch`` on the same inputs; a grasp's result does not depend on which process simulates
it, so the results equal a local run. Hand spec and scaled assets travel through Ray's object store; the driver
writes each batch's results in batch order through the store's journalled update, so a killed driver resumes with
the same command (grasps with results are skipped), as a local run does.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from adfg_warp.scaleout.ray_runner import (
    Stopwatch,
    WorkerTimes,
    cluster,
    in_order,
    init_worker,
    task_options,
    window,
    worker_device,
    worker_info,
)


def validate_batch(spec, q, obj, finger, cfg, device, *assets):
    """One simulation batch on a worker: ``(SixAxisResult, stage seconds, worker info)``."""
    from adfg_warp.validation.commands import _validate_batch

    clock = Stopwatch()
    init_worker()
    result, seconds = _validate_batch(spec, list(assets), q, obj, finger, cfg, device)
    return result, seconds, {**worker_info(), "seconds": clock()}


def validate_on_ray(address: str, inputs, batches: list[np.ndarray], cfg, device: str, times,
                    write: Callable[[np.ndarray, object], None]) -> dict:
    """Simulate ``batches`` (row indices into ``inputs``, a :class:`ValidationInputs`) on the Ray cluster at
    ``address``; ``write(idx, result)`` per batch in order; stage seconds added to ``times``. Returns the summary's
    ``ray`` section."""
    workers = WorkerTimes()
    with cluster(address) as ray:
        spec_ref = ray.put(inputs.spec)
        task = ray.remote(validate_batch).options(**task_options(device))
        obj = inputs.grasp_object
        used_of = [np.unique(obj[idx]) for idx in batches]
        last_use = {int(o): k for k, used in enumerate(used_of) for o in used}
        refs: dict[int, object] = {}

        def submit(k: int):
            idx, used = batches[k], used_of[k]
            for o in used.tolist():
                if o not in refs:
                    refs[o] = ray.put(inputs.assets[o])
            ref = task.remote(spec_ref, inputs.q[idx], np.searchsorted(used, obj[idx]), inputs.grasp_finger[idx],
                              cfg, worker_device(device), *[refs[o] for o in used.tolist()])
            for o in used.tolist():
                if last_use[o] == k:
                    del refs[o]  # batches follow object order; the tasks that need it hold their own reference
            return ref

        for k, (result, seconds, info) in in_order(ray, submit, range(len(batches)), window(ray, device)):
            times.add(seconds)
            workers.add(info, info["seconds"], len(batches[k]))
            write(batches[k], result)
        return workers.report(ray)
