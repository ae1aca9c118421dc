"""``adfg-warp synth --ray``: the run's work units as Ray tasks; this process (the driver) writes the dataset.

The driver is :func:`~adfg_warp.synthesis.pipeline.run_synth` itself (same plan, plan hash, store, journal and
checksums, same resume); only where a unit is computed changes (its ``results`` hook). Each task gets the unit, the
run's shared setup and the unscaled assets of the unit's objects from Ray's object store (no shared filesystem), and
calls the same :meth:`_SynthJob.unit_records` a local run calls, whose core is the pure
:func:`~adfg_warp.synthesis.pipeline.synthesize`. Results come back in plan order and are committed one by one.
"""

from __future__ import annotations

import dataclasses
import uuid
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np

from adfg_warp.hands.spec import HandSpec
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.scaleout.ray_runner import (
    Stopwatch,
    WorkerTimes,
    cluster,
    crash_for_tests,
    in_order,
    init_worker,
    require_ray,
    task_options,
    window,
    worker_device,
    worker_info,
)
from adfg_warp.synthesis.pipeline import SynthRequest, _SynthJob, run_synth
from adfg_warp.synthesis.plan import ObjectSource, SynthPlan, WorkUnit


class _Setup(NamedTuple):
    """What every task of one run shares (put in the object store once)."""

    key: str
    """Run id: a worker process keeps the hand of the run it last served."""
    req: SynthRequest
    """The request, with the device the task sees."""
    config: dict
    """The merged config (hand overrides applied)."""
    spec: HandSpec
    plan: SynthPlan


class _ShippedAssets:
    """The unscaled assets of one unit's objects, as the driver loaded them (the task's ``job.cache``)."""

    def __init__(self, assets: dict[str, ObjectAsset]):
        self.assets = assets

    def get(self, source: ObjectSource) -> ObjectAsset:
        return self.assets[source.name]


_worker_jobs: dict[str, _SynthJob] = {}
"""Per worker process: the job of the run it serves (hand model and object bases are built once per process)."""


def _worker_job(setup: _Setup) -> _SynthJob:
    from adfg_warp.hands.model import HandModel
    from adfg_warp.synthesis.pipeline import BaseCache
    from adfg_warp.timing import StageTimes

    job = _worker_jobs.get(setup.key)
    if job is None:
        init_worker()
        _worker_jobs.clear()
        device = setup.req.device
        hand = HandModel.from_spec(setup.spec, device, seed=setup.req.seed)
        job = _SynthJob(req=setup.req, config=setup.config, spec=setup.spec, hand=hand, plan=setup.plan, store=None,
                        cache=None, bases=BaseCache(setup.config, device), times=StageTimes(device))
        _worker_jobs[setup.key] = job
    return job


def synth_unit(setup: _Setup, unit: WorkUnit, names: list[str], *assets: ObjectAsset):
    """One unit on a worker: ``(records, /objects rows, stage seconds, worker info)``."""
    from adfg_warp.timing import StageTimes

    clock = Stopwatch()
    job = _worker_job(setup)
    job.cache = _ShippedAssets(dict(zip(names, assets)))
    job.times = StageTimes(setup.req.device)
    rec, rows = job.unit_records(unit)
    crash_for_tests(unit.unit_id)
    return rec, rows, job.times.seconds, {**worker_info(), "seconds": clock()}


class RayUnits:
    """The ``results`` hook of :func:`run_synth`: each unit a Ray task, results yielded in plan order."""

    def __init__(self, ray, device: str):
        self.ray, self.device = ray, device
        self.workers = WorkerTimes()

    def __call__(self, job: _SynthJob, todo: list[WorkUnit]) -> Iterator[tuple[WorkUnit, dict, list[dict]]]:
        ray, plan = self.ray, job.plan
        setup = _Setup(uuid.uuid4().hex, dataclasses.replace(job.req, device=worker_device(self.device)),
                       job.config, job.spec, plan)
        setup_ref = ray.put(setup)
        task = ray.remote(synth_unit).options(**task_options(self.device))
        objects_of = {u.unit_id: np.unique(plan.entries_of(u)[0]).tolist() for u in todo}
        last_use = {o: u.unit_id for u in todo for o in objects_of[u.unit_id]}
        refs: dict[int, object] = {}

        def submit(unit: WorkUnit):
            objects = objects_of[unit.unit_id]
            for o in objects:
                if o not in refs:
                    refs[o] = ray.put(job.cache.get(plan.objects[o]))
            ref = task.remote(setup_ref, unit, [plan.objects[o].name for o in objects], *[refs[o] for o in objects])
            for o in objects:
                if last_use[o] == unit.unit_id:
                    del refs[o]  # units follow object order: the tasks that need it hold their own reference
            return ref

        for unit, (rec, rows, seconds, info) in in_order(ray, submit, todo, window(ray, self.device)):
            job.times.add(seconds)
            self.workers.add(info, info["seconds"], unit.grasp_stop - unit.grasp_start)
            yield unit, rec, rows


def run_synth_on_ray(req: SynthRequest, address: str) -> dict:
    """:func:`run_synth` with its units on the Ray cluster at ``address`` (``""``: Ray's default); the summary
    gains a ``ray`` section (resources, per-worker units, grasps and seconds)."""
    require_ray()  # before anything is written
    with cluster(address) as ray:
        units = RayUnits(ray, req.device)
        summary = run_synth(req, results=units)
        summary["ray"] = units.workers.report(ray)
    return summary
