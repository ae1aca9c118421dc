"""The ``synth`` job: plan → work units → (init, optimize, metrics, filter) → resumable HDF5 dataset.

:func:`synthesize` is the pure entry point (hand, objects, config → per-grasp records) that a Ray task or any
other driver can call unchanged; :func:`run_synth` is the single-process driver behind ``adfg-warp synth``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from tqdm import tqdm

from adfg_warp.config import load_stage_config, merge
from adfg_warp.dataset.store import REJECT_REASONS, GraspStore
from adfg_warp.energy.config import OPTIONS_SECTION
from adfg_warp.errors import AssetError, ConfigError
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import HandSpec, list_builtin_hands, load_hand_spec, spec_to_dict
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.categories import CATEGORIES
from adfg_warp.objects.model import ObjectBase, ObjectModel
from adfg_warp.objects.scales import scale_sizes
from adfg_warp.synthesis.batch import LOSS_TERMS, synthesize_batch
from adfg_warp.synthesis.context import SynthContext
from adfg_warp.synthesis.plan import ObjectSource, SynthPlan, WorkUnit, file_objects, procedural_objects
from adfg_warp.synthesis.release import SECTION as RELEASE_SECTION
from adfg_warp.timing import StageTimes, stage_of


@dataclass
class SynthRequest:
    """Everything ``adfg-warp synth`` needs, after CLI parsing and config merging."""

    out: Path
    config: dict
    device: str
    seed: int = 0
    hand: str = "shadow"
    categories: tuple[str, ...] = ("drill",)
    objects: int = 1
    scales: int = 15
    scale_subset: tuple[int, ...] | None = None
    grasps: int = 8
    mesh_dir: Path | None = None
    keep_rejected: bool = False
    overwrite: bool = False
    progress: bool = True


def parse_categories(text: str | None) -> tuple[str, ...]:
    """``"drill"``, ``"drill,stapler"`` or ``"all"`` → category names (validated)."""
    if text is None or text == "":
        return ("drill",)
    names = CATEGORIES if text == "all" else tuple(t.strip() for t in text.split(",") if t.strip())
    for name in names:
        if name not in CATEGORIES:
            raise ConfigError(f"--category {name!r}: choose from {', '.join(CATEGORIES)} or 'all'")
    return names


def _generate(source: ObjectSource) -> ObjectAsset:
    from adfg_warp.objects.generators import generate

    asset = generate(source.category, source.seed)
    return ObjectAsset(name=source.name, category=asset.category, vertices=asset.vertices, faces=asset.faces,
                       face_labels=asset.face_labels, source=asset.source, seed=asset.seed, meta=asset.meta)


class _ObjectCache:
    """Loads (generates or reads) each object once per process.

    :meth:`prefetch` generates procedural objects on one background thread, in the order given, while the device
    works on earlier units (generation is host-only and a pure function of category and seed, so the assets are
    the same as when generated on first use)."""

    def __init__(self, device: str = "cpu", seed: int = 0):
        self._assets: dict[str, ObjectAsset] = {}
        self._labelers: dict = {}
        self._pending: dict = {}
        self._pool = None
        self.device, self.seed = device, seed

    def prefetch(self, sources: list[ObjectSource]) -> None:
        from concurrent.futures import ThreadPoolExecutor

        todo = [s for s in sources if s.path is None and s.name not in self._assets and s.name not in self._pending]
        if not todo:
            return
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="adfg-objects")
        for source in todo:
            self._pending[source.name] = self._pool.submit(_generate, source)

    def close(self) -> None:
        if self._pool is not None:
            for future in self._pending.values():
                future.cancel()
            self._pool.shutdown(wait=True)
            self._pool = None
        self._pending.clear()

    def get(self, source: ObjectSource) -> ObjectAsset:
        if source.name not in self._assets:
            if source.name in self._pending:
                asset = self._pending.pop(source.name).result()
            elif source.path is None:
                asset = _generate(source)
            else:
                from adfg_warp.objects.store import load_asset

                asset = load_asset(source.path, category=source.category)
                if asset.face_labels is None or not np.any(asset.face_labels == PartLabel.FUNCTIONAL):
                    if source.category not in self._labelers:
                        from adfg_warp.affordance.transfer import CategoryLabeler
                        from adfg_warp.device import torch_device

                        self._labelers[source.category] = CategoryLabeler(source.category, seed=self.seed,
                                                                          device=torch_device(self.device))
                    asset = self._labelers[source.category].label(asset)
            if asset.face_labels is None or not np.any(asset.face_labels == PartLabel.FUNCTIONAL):
                raise AssetError(f"{source.path or source.name}: no functional-part faces; label it with "
                                 "`adfg-warp affordance transfer` first")
            self._assets[source.name] = asset
        return self._assets[source.name]


def build_plan(req: SynthRequest, config: dict | None = None) -> SynthPlan:
    """The deterministic plan of a request (objects, scale grid, unit size); ``config``: the run's merged config
    (default ``req.config``)."""
    config = req.config if config is None else config
    if req.mesh_dir is not None:
        from adfg_warp.objects.store import list_asset_files

        paths = list_asset_files(req.mesh_dir)
        if not paths:
            raise AssetError(f"--mesh-dir {req.mesh_dir}: no assets found (prepare them with `adfg-warp assets "
                             "ingest ... --out DIR`)")
        objects = file_objects(paths, req.categories)  # each asset's own category; only those of --category
    else:
        if req.objects < 1:
            raise ConfigError(f"--objects {req.objects}: need at least 1")
        objects = procedural_objects(list(req.categories), req.objects, req.seed)
    if req.scales < 1 or req.grasps < 1:
        raise ConfigError("--scales and --grasps must be at least 1")
    sizes = []
    for source in objects:
        sizes.append(tuple(float(s) for s in scale_sizes(source.category, req.scales)))
    subset = tuple(range(req.scales)) if req.scale_subset is None else tuple(req.scale_subset)
    if any(not 0 <= s < req.scales for s in subset):
        raise ConfigError(f"--scale-subset {subset}: indices must lie in 0..{req.scales - 1}")
    unit_size = int(config["batch"]["unit_grasps_cuda" if req.device != "cpu" else "unit_grasps_cpu"])
    return SynthPlan(objects=objects, scale_sizes=tuple(sizes), scale_indices=subset, grasps_per_entry=req.grasps,
                     unit_size=max(1, unit_size), seed=req.seed)


def synthesize(hand: HandModel, spec: HandSpec, assets: list[ObjectAsset], object_index: np.ndarray,
               grasp_index: np.ndarray, config: dict, device: str, seed: int, *,
               bases: BaseCache | None = None, times: StageTimes | None = None) -> dict[str, np.ndarray]:
    """Pure entry point: grasps for the given (already scaled) assets → per-grasp records (dict of arrays).

    ``object_index [B]`` selects each grasp's asset in ``assets``; ``grasp_index [B]`` is its index within its
    (object, scale) entry (it picks the initialization variant). Same inputs and seed, same records: bit for bit on
    the CPU; on a GPU, atomic gradient sums can flip borderline grasps (docs/kernels.md). ``bases`` optionally reuses
    the samples and SDF grids of the same meshes at other scales (a speed-up only); ``times`` (optional) accumulates
    the seconds of each stage (``context``, ``init``, ``optimize``, ``release`` when on, ``metrics``).
    """
    with stage_of(times)("context"):
        ctx = SynthContext.build(hand, spec, assets, config, device,
                                 bases=bases.lookup(assets) if bases is not None else None)
    return synthesize_batch(ctx, object_index, grasp_index, seed, times=times)


class BaseCache:
    """One :class:`ObjectBase` per object (samples, centre of mass, SDF grid at its stored size). A uniformly scaled
    mesh has uniformly scaled samples and SDF, so every scale of an object is derived from its base; the results do
    not depend on which scales a process saw first (a resumed run computes exactly what an uninterrupted one does),
    and the host-side work per (object, scale) is only its BVH."""

    def __init__(self, config: dict, device: str):
        oc = config["objects"]
        self.settings = {"point_count": int(oc["point_count"]), "sdf_res": int(oc["sdf_res"]),
                         "affordance_point_count": int(oc["affordance_points"])}
        self.device = device
        self._bases: dict[str, ObjectBase] = {}

    def add(self, base: ObjectAsset) -> None:
        """Compute the base of an unscaled asset once."""
        if base.name not in self._bases:
            self._bases[base.name] = ObjectModel.base_of(base, self.device, **self.settings)

    def lookup(self, assets: list[ObjectAsset]) -> list:
        """Per asset, its object's base (``None`` for objects never added)."""
        return [self._bases.get(a.name) for a in assets]


class UnitObjects(NamedTuple):
    """The objects of one work unit: its distinct (object, scale) entries, their scaled assets, and per grasp."""

    entries: list[tuple[int, int]]
    """The unit's (object index, scale index) entries, sorted."""
    assets: list[ObjectAsset]
    """The scaled asset of each entry."""
    rows: list[dict]
    """The unit's ``/objects`` rows (one per distinct object of the plan, unscaled)."""
    grasp_entry: np.ndarray
    """Entry (index into ``entries`` / ``assets``) of each grasp [G], int32."""
    grasp_object: np.ndarray
    """Plan object index of each grasp [G]."""
    grasp_scale: np.ndarray
    """Scale index of each grasp [G]."""
    grasp_within: np.ndarray
    """Index of each grasp within its (object, scale) entry [G] (picks the initialization variant)."""


@dataclass
class _Tally:
    """Running counts of a synth run (the JSON summary's numbers)."""

    grasps: int = 0
    accepted: int = 0
    stored: int = 0
    compute_s: float = 0.0
    rejected_by: dict[str, int] = field(default_factory=dict)

    def add(self, rec: dict) -> None:
        accepted = rec["accepted"].astype(bool)
        self.grasps += len(accepted)
        self.accepted += int(accepted.sum())
        for bit, name in enumerate(REJECT_REASONS):
            count = int(np.count_nonzero(rec["reject_mask"] & (1 << bit)))
            self.rejected_by[name] = self.rejected_by.get(name, 0) + count


@dataclass
class _SynthJob:
    """What every unit of one ``run_synth`` call shares: hand, plan, merged config, caches, store, timers."""

    req: SynthRequest
    config: dict
    """``req.config`` with the hand's ``hand_overrides`` section merged in."""
    spec: HandSpec
    hand: HandModel
    plan: SynthPlan
    store: GraspStore
    cache: _ObjectCache
    bases: BaseCache
    times: StageTimes

    def unit_objects(self, unit: WorkUnit) -> UnitObjects:
        """The scaled assets of a unit's (object, scale) entries, its /objects rows and each grasp's entry."""
        plan, cache = self.plan, self.cache
        obj, scale, within = plan.entries_of(unit)
        entries = sorted(set(zip(obj.tolist(), scale.tolist())))
        entry_of = {e: i for i, e in enumerate(entries)}
        assets, rows = [], []
        for o, s in entries:
            base = cache.get(plan.objects[o])
            self.bases.add(base)
            assets.append(base.scaled(plan.scale_sizes[o][s]))
        for o in sorted(set(obj.tolist())):
            base = cache.get(plan.objects[o])
            rows.append({"name": plan.objects[o].name, "category": base.category, "source": base.source,
                         "seed": -1 if base.seed is None else int(base.seed),
                         "file_hash": str(base.meta.get("file_hash", "")), "extent": base.extent,
                         "scale_sizes": np.asarray(plan.scale_sizes[o]), "vertices": base.vertices,
                         "faces": base.faces, "face_labels": base.face_labels,
                         "raw_to_canonical": base.raw_to_canonical})
        local = np.array([entry_of[(o, s)] for o, s in zip(obj.tolist(), scale.tolist())], np.int32)
        return UnitObjects(entries, assets, rows, local, obj, scale, within)

    def unit_records(self, unit: WorkUnit) -> tuple[dict, list[dict]]:
        """The records of one unit (``/grasps`` fields) and its ``/objects`` rows."""
        plan = self.plan
        with stage_of(self.times)("objects"):
            u = self.unit_objects(unit)
        rec = synthesize(self.hand, self.spec, u.assets, u.grasp_entry, u.grasp_within, self.config,
                         self.req.device, plan.unit_seed(unit), bases=self.bases, times=self.times)
        rec["object_name"] = [plan.objects[o].name for o in u.grasp_object]
        rec["scale_index"] = u.grasp_scale.astype(np.int16)
        # Per (object, scale) entry, not per grasp (an asset's extent is a reduction over its vertices).
        size = np.array([plan.scale_sizes[o][s] for o, s in u.entries], np.float64)
        extent = np.array([self.cache.get(plan.objects[o]).extent for o, _ in u.entries], np.float64)
        rec["object_scale"] = size[u.grasp_entry].astype(np.float32)
        rec["scale_factor"] = (size / extent)[u.grasp_entry].astype(np.float32)
        rec["unit_id"] = np.full(len(u.grasp_object), unit.unit_id, np.int32)
        return rec, u.rows

    def run_units(self, todo: list[WorkUnit], tally: _Tally, bar, results: UnitResults | None = None) -> None:
        """Compute and commit each unit of ``todo`` in order (updates ``tally`` and the progress bar). ``results``
        computes the units elsewhere (e.g. on a Ray cluster, ``adfg_warp.scaleout``); default: in this process."""
        t0 = time.perf_counter()
        for unit, rec, rows in (results or local_results)(self, todo):
            tally.add(rec)
            synthesized = np.asarray(rec["reject_mask"])  # every grasp made, stored or not (dataset stats)
            if not self.req.keep_rejected:
                accepted = rec["accepted"].astype(bool)
                rec = {k: (np.asarray(v)[accepted] if k != "object_name" else [n for n, a in zip(v, accepted) if a])
                       for k, v in rec.items()}
            tally.stored += len(rec["object_name"])
            with self.times.stage("write"):
                self.store.commit_unit(unit.unit_id, rec, rows, synthesized=synthesized)
            tally.compute_s += time.perf_counter() - t0
            bar.update(unit.grasp_stop - unit.grasp_start)
            t0 = time.perf_counter()


UnitResults = Callable[[_SynthJob, list[WorkUnit]], Iterator[tuple[WorkUnit, dict, list[dict]]]]
"""``results(job, todo)`` → ``(unit, records, /objects rows)`` of each unit of ``todo``, in the order of ``todo``
(what :meth:`_SynthJob.unit_records` returns for it)."""


def local_results(job: _SynthJob, todo: list[WorkUnit]) -> Iterator[tuple[WorkUnit, dict, list[dict]]]:
    """The units computed one after another in this process."""
    for unit in todo:
        yield (unit, *job.unit_records(unit))


def dataset_config(config: dict) -> dict:
    """The config as a dataset records it (its ``config`` attribute and plan hash): ``loss_options`` and ``release``
    are each left out while they equal the packaged defaults, so that a dataset written before they were part of the
    synthesis config keeps its plan hash (and resumes); a section with any changed key is recorded in full."""
    defaults = load_stage_config("synth")
    return {k: v for k, v in config.items() if not (k in (OPTIONS_SECTION, RELEASE_SECTION) and v == defaults.get(k))}


def run_synth(req: SynthRequest, *, results: UnitResults | None = None) -> dict:
    """Run (or resume) a synthesis job; returns the JSON summary. ``results``: where the units are computed
    (:data:`UnitResults`; default: in this process); the store is written here either way, in plan order."""
    t_start = time.perf_counter()
    spec = load_hand_spec(req.hand)
    config = config_for_hand(req.config, spec)
    plan = build_plan(req, config)
    hand = HandModel.from_spec(spec, req.device, seed=req.seed)
    recorded = dataset_config(config)
    identity = {"hand": spec_to_dict(spec), "config": recorded, "mesh_dir": str(req.mesh_dir),
                "keep_rejected": req.keep_rejected}
    plan_hash = plan.digest(identity)
    joint_names = [j.name for j in spec.joints if j.movable]
    if req.out.exists() and not req.overwrite:
        store = GraspStore.open(req.out)
        attrs = store.attrs()
        if attrs.get("plan_hash") != plan_hash:
            raise ConfigError(f"{req.out}: was made by a different command or config (plan {attrs.get('plan_hash')}"
                              f", this command {plan_hash}); use another --out, or --overwrite to start over")
        resumed = True
    else:
        store = GraspStore.create(
            req.out, hand=spec.name, hand_spec=json.dumps(spec_to_dict(spec)), joint_names=joint_names,
            dof_names=spec.dof_names, functional_fingers=[f.name for f in spec.functional],
            loss_terms=list(LOSS_TERMS), scale_count=req.scales, config=recorded, plan_hash=plan_hash,
            overwrite=req.overwrite)
        resumed = False
    done = store.committed_units()
    units = plan.units()
    todo = [u for u in units if u.unit_id not in done]
    job = _SynthJob(req=req, config=config, spec=spec, hand=hand, plan=plan, store=store,
                    cache=_ObjectCache(req.device, req.seed), bases=BaseCache(config, req.device),
                    times=StageTimes(req.device))
    if results is None:  # elsewhere (``results``), the executor makes or ships the objects itself
        first_use = dict.fromkeys(o for u in todo for o in np.unique(plan.entries_of(u)[0]).tolist())
        job.cache.prefetch([plan.objects[o] for o in first_use])
    tally = _Tally()
    bar = tqdm(total=plan.grasp_count, initial=plan.grasp_count - sum(u.grasp_stop - u.grasp_start for u in todo),
               desc="synth", unit="grasp", disable=not req.progress)
    try:
        job.run_units(todo, tally, bar, results)
    finally:
        job.cache.close()
        bar.close()
    store.mark_complete()
    wall = time.perf_counter() - t_start
    return {
        "out": str(req.out), "hand": spec.name, "device": req.device, "resumed": resumed,
        "units_total": len(units), "units_run": len(todo), "grasps_planned": plan.grasp_count,
        "grasps_run": tally.grasps, "accepted": tally.accepted, "stored": tally.stored,
        "dataset_grasps": store.grasp_count(), "rejected_by": tally.rejected_by,
        "pass_rate": tally.accepted / tally.grasps if tally.grasps else None,
        "wall_s": round(wall, 3), "compute_s": round(tally.compute_s, 3), "timings_s": job.times.rounded(),
        "grasps_per_s": round(tally.grasps / tally.compute_s, 2) if tally.compute_s > 0 else None,
    }


def load_synth_config(user_file=None, overrides=None) -> dict:
    """``configs/synth.yaml``, then the user's file, then ``--set`` overrides."""
    return load_stage_config("synth", user_file, overrides)


def config_for_hand(config: dict, hand: str | HandSpec) -> dict:
    """The synthesis config for ``hand`` (a spec or a built-in name): the packaged defaults, then the hand spec's
    ``synthesis:`` section, then ``config``'s own ``hand_overrides[name]``, then every value in which ``config``
    differs from the packaged defaults (the user's file and ``--set``, so they win over the hand's settings)."""
    if not isinstance(hand, HandSpec) and hand in list_builtin_hands():
        hand = load_hand_spec(hand)
    name = hand.name if isinstance(hand, HandSpec) else str(hand)  # a name that is no built-in: no spec section
    own = (hand.synthesis, f"{hand.source}: synthesis") if isinstance(hand, HandSpec) else (None, "")
    base = load_stage_config("synth")
    out = base
    for section, source in (own, ((config.get("hand_overrides") or {}).get(name),
                                  f"synth config: hand_overrides.{name}")):
        if section:
            out = merge(out, section, source=source)
    return merge(out, _changed(config, base), source="synth config")


def _changed(config: dict, base: dict) -> dict:
    """The entries of ``config`` whose values differ from ``base`` (nested mappings compared key by key)."""
    out = {}
    for key, value in config.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            sub = _changed(value, base[key])
            if sub:
                out[key] = sub
        elif base.get(key) != value:
            out[key] = value
    return out
