"""The ``synth`` job: plan → work units → (init, optimize, metrics, filter) → resumable HDF5 dataset.

:func:`synthesize` is the pure entry point (hand, objects, config → per-grasp records) that a Ray task or any
other driver can call unchanged; :func:`run_synth` is the single-process driver behind ``adfg-warp synth``.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from adfg_warp.config import load_stage_config, merge
from adfg_warp.dataset.store import REJECT_REASONS, GraspStore
from adfg_warp.errors import AssetError, ConfigError
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import HandSpec, load_hand_spec, spec_to_dict
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.categories import CATEGORIES
from adfg_warp.objects.model import ObjectBase, ObjectModel
from adfg_warp.objects.scales import scale_sizes
from adfg_warp.synthesis.optimize import LOSS_TERMS, SynthContext, synthesize_batch
from adfg_warp.synthesis.plan import ObjectSource, SynthPlan, WorkUnit, file_objects, procedural_objects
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


def build_plan(req: SynthRequest) -> SynthPlan:
    """The deterministic plan of a request (objects, scale grid, unit size)."""
    if req.mesh_dir is not None:
        from adfg_warp.objects.store import list_asset_files

        paths = list_asset_files(req.mesh_dir)
        if not paths:
            raise AssetError(f"--mesh-dir {req.mesh_dir}: no assets found (prepare them with `adfg-warp assets "
                             "ingest ... --out DIR`)")
        if len(req.categories) != 1:
            raise ConfigError("--mesh-dir takes exactly one --category (the category of every mesh in it)")
        objects = file_objects(paths, lambda _: req.categories[0])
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
    unit_size = int(req.config["batch"]["unit_grasps_cuda" if req.device != "cpu" else "unit_grasps_cpu"])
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
    the seconds of each stage (``context``, ``init``, ``optimize``, ``metrics``).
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


def _records_for_unit(hand, spec, plan: SynthPlan, unit: WorkUnit, cache: _ObjectCache, config, device,
                      bases: BaseCache, times: StageTimes | None = None):
    with stage_of(times)("objects"):
        assets, objects, local, obj, scale, within, entries = _unit_objects(plan, unit, cache, bases)
    rec = synthesize(hand, spec, assets, local, within, config, device, plan.unit_seed(unit), bases=bases,
                     times=times)
    rec["object_name"] = [plan.objects[o].name for o in obj]
    rec["scale_index"] = scale.astype(np.int16)
    # Per (object, scale) entry, not per grasp (an asset's extent is a reduction over its vertices).
    size = np.array([plan.scale_sizes[o][s] for o, s in entries], np.float64)
    extent = np.array([cache.get(plan.objects[o]).extent for o, _ in entries], np.float64)
    rec["object_scale"] = size[local].astype(np.float32)
    rec["scale_factor"] = (size / extent)[local].astype(np.float32)
    rec["unit_id"] = np.full(len(obj), unit.unit_id, np.int32)
    return rec, objects


def _unit_objects(plan: SynthPlan, unit: WorkUnit, cache: _ObjectCache, bases: BaseCache):
    """The scaled assets of a unit's (object, scale) entries, its /objects rows and each grasp's entry index."""
    obj, scale, within = plan.entries_of(unit)
    entries = sorted(set(zip(obj.tolist(), scale.tolist())))
    entry_of = {e: i for i, e in enumerate(entries)}
    assets, objects = [], []
    for o, s in entries:
        source = plan.objects[o]
        base = cache.get(source)
        bases.add(base)
        assets.append(base.scaled(plan.scale_sizes[o][s]))
    for o in sorted(set(obj.tolist())):
        base = cache.get(plan.objects[o])
        objects.append({"name": plan.objects[o].name, "category": base.category, "source": base.source,
                        "seed": -1 if base.seed is None else int(base.seed),
                        "file_hash": str(base.meta.get("file_hash", "")), "extent": base.extent,
                        "scale_sizes": np.asarray(plan.scale_sizes[o]), "vertices": base.vertices,
                        "faces": base.faces, "face_labels": base.face_labels})
    local = np.array([entry_of[(o, s)] for o, s in zip(obj.tolist(), scale.tolist())], np.int32)
    return assets, objects, local, obj, scale, within, entries


def run_synth(req: SynthRequest) -> dict:
    """Run (or resume) a synthesis job; returns the JSON summary."""
    t_start = time.perf_counter()
    spec = load_hand_spec(req.hand)
    req.config = config_for_hand(req.config, spec.name)
    plan = build_plan(req)
    hand = HandModel.from_spec(spec, req.device, seed=req.seed)
    identity = {"hand": spec_to_dict(spec), "config": req.config, "mesh_dir": str(req.mesh_dir),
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
            loss_terms=list(LOSS_TERMS), scale_count=req.scales, config=req.config, plan_hash=plan_hash,
            overwrite=req.overwrite)
        resumed = False
    done = store.committed_units()
    units = plan.units()
    todo = [u for u in units if u.unit_id not in done]
    cache = _ObjectCache(req.device, req.seed)
    bases = BaseCache(req.config, req.device)
    first_use = dict.fromkeys(o for u in todo for o in np.unique(plan.entries_of(u)[0]).tolist())
    cache.prefetch([plan.objects[o] for o in first_use])
    counts = {"grasps": 0, "accepted": 0, "stored": 0, "compute_s": 0.0}
    rejected: dict[str, int] = {}
    times = StageTimes(req.device)
    bar = tqdm(total=plan.grasp_count, initial=plan.grasp_count - sum(u.grasp_stop - u.grasp_start for u in todo),
               desc="synth", unit="grasp", disable=not req.progress)
    try:
        _run_units(req, hand, spec, plan, todo, cache, bases, store, times, counts, rejected, bar)
    finally:
        cache.close()
        bar.close()
    t_compute = counts.pop("compute_s")
    store.mark_complete()
    wall = time.perf_counter() - t_start
    return {
        "out": str(req.out), "hand": spec.name, "device": req.device, "resumed": resumed,
        "units_total": len(units), "units_run": len(todo), "grasps_planned": plan.grasp_count,
        "grasps_run": counts["grasps"], "accepted": counts["accepted"], "stored": counts["stored"],
        "dataset_grasps": store.grasp_count(), "rejected_by": rejected,
        "pass_rate": counts["accepted"] / counts["grasps"] if counts["grasps"] else None,
        "wall_s": round(wall, 3), "compute_s": round(t_compute, 3), "timings_s": times.rounded(),
        "grasps_per_s": round(counts["grasps"] / t_compute, 2) if t_compute > 0 else None,
    }


def _run_units(req: SynthRequest, hand, spec, plan: SynthPlan, todo: list[WorkUnit], cache: _ObjectCache,
               bases: BaseCache, store: GraspStore, times: StageTimes, counts: dict, rejected: dict, bar) -> None:
    """Compute and commit each unit of ``todo`` in order (updates ``counts``, ``rejected`` and the progress bar)."""
    for unit in todo:
        t0 = time.perf_counter()
        rec, objects = _records_for_unit(hand, spec, plan, unit, cache, req.config, req.device, bases, times)
        accepted = rec["accepted"].astype(bool)
        counts["grasps"] += len(accepted)
        counts["accepted"] += int(accepted.sum())
        for bit, name in enumerate(REJECT_REASONS):
            rejected[name] = rejected.get(name, 0) + int(np.count_nonzero(rec["reject_mask"] & (1 << bit)))
        if not req.keep_rejected:
            rec = {k: (np.asarray(v)[accepted] if k != "object_name" else [n for n, a in zip(v, accepted) if a])
                   for k, v in rec.items()}
        counts["stored"] += len(rec["object_name"])
        with times.stage("write"):
            store.commit_unit(unit.unit_id, rec, objects)
        counts["compute_s"] += time.perf_counter() - t0
        bar.update(unit.grasp_stop - unit.grasp_start)


def load_synth_config(user_file=None, overrides=None) -> dict:
    """``configs/synth.yaml``, then the user's file, then ``--set`` overrides."""
    return load_stage_config("synth", user_file, overrides)


def config_for_hand(config: dict, hand: str) -> dict:
    """The config with its ``hand_overrides[hand]`` section merged in (unchanged when there is none)."""
    section = (config.get("hand_overrides") or {}).get(hand)
    if not section:
        return config
    return merge(config, section, source=f"synth config: hand_overrides.{hand}")
