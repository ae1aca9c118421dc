"""The synthesis plan: which (object, scale, grasp) triples a run makes, split into deterministic work units.

A plan is a pure function of its inputs, so a restarted run recomputes the same units and the dataset store can
skip the ones already written. Each grasp has a global index; a unit covers a contiguous range of them.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adfg_warp.errors import AssetError, ConfigError
from adfg_warp.objects.asset import procedural_name
from adfg_warp.objects.store import stored_category


@dataclass(frozen=True)
class ObjectSource:
    """Where one object comes from: a procedural generator seed or an ingested asset directory entry."""

    name: str
    category: str
    seed: int | None = None
    """Generator seed (procedural objects)."""
    path: str | None = None
    """Asset file (ingested objects)."""


@dataclass(frozen=True)
class WorkUnit:
    """A contiguous range of grasps, all computed in one batch."""

    unit_id: int
    grasp_start: int
    grasp_stop: int


@dataclass(frozen=True)
class SynthPlan:
    """Objects × scales × grasps per (object, scale), split into units of at most ``unit_size`` grasps.

    Global grasp index ``i`` → entry ``i // grasps_per_entry`` → object ``entry // scale_count`` and scale
    ``entry % scale_count``; ``i % grasps_per_entry`` is the grasp's index within its (object, scale).
    """

    objects: tuple[ObjectSource, ...]
    scale_sizes: tuple[tuple[float, ...], ...]
    """Per object, OBB max extent at each scale [m]."""
    scale_indices: tuple[int, ...]
    """Which scales of the grid this run synthesizes (all by default)."""
    grasps_per_entry: int
    unit_size: int
    seed: int

    @property
    def entry_count(self) -> int:
        return len(self.objects) * len(self.scale_indices)

    @property
    def grasp_count(self) -> int:
        return self.entry_count * self.grasps_per_entry

    def units(self) -> list[WorkUnit]:
        """The work units in order (unit ids are 0, 1, 2, …)."""
        out = []
        for uid, start in enumerate(range(0, self.grasp_count, self.unit_size)):
            out.append(WorkUnit(uid, start, min(start + self.unit_size, self.grasp_count)))
        return out

    def entries_of(self, unit: WorkUnit) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For each grasp of ``unit``: (object index, scale index, grasp index within its entry)."""
        g = np.arange(unit.grasp_start, unit.grasp_stop)
        entry = g // self.grasps_per_entry
        obj = entry // len(self.scale_indices)
        scale = np.asarray(self.scale_indices)[entry % len(self.scale_indices)]
        return obj, scale, g % self.grasps_per_entry

    def unit_seed(self, unit: WorkUnit) -> int:
        """Seed of a unit's random draws: depends on the run seed and the unit's grasp range only."""
        digest = hashlib.sha256(f"{self.seed}:{unit.grasp_start}:{unit.grasp_stop}".encode()).digest()
        return int.from_bytes(digest[:4], "little")

    def digest(self, extra: dict) -> str:
        """Hash of everything that decides the grasps (plan + the settings in ``extra``)."""
        payload = {
            "objects": [o.__dict__ for o in self.objects], "scale_sizes": self.scale_sizes,
            "scale_indices": self.scale_indices, "grasps_per_entry": self.grasps_per_entry,
            "unit_size": self.unit_size, "seed": self.seed, "extra": extra,
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:16]


def procedural_objects(categories: list[str], count: int, seed: int) -> tuple[ObjectSource, ...]:
    """``count`` procedural objects per category; object ``k`` uses generator seed ``seed · 100000 + k`` and is
    named as ``adfg-warp assets generate`` names that seed's object (:func:`procedural_name`)."""
    out = []
    for category in categories:
        for k in range(count):
            s = seed * 100_000 + k
            out.append(ObjectSource(name=procedural_name(category, s), category=category, seed=s))
    return tuple(out)


def file_objects(paths: list[Path], categories: tuple[str, ...]) -> tuple[ObjectSource, ...]:
    """Stored assets (sorted by path for a stable order), each with the category recorded when it was ingested or
    generated (``assets.json`` / its ``.npz``); only those of ``categories`` are kept. A bare PLY (no recorded
    category) takes the one category given; raises :class:`ConfigError` when several are given for it, and
    :class:`AssetError` when no asset is of ``categories``."""
    out, found = [], set()
    for path in sorted(Path(p) for p in paths):
        category = stored_category(path)
        if category is None:
            if len(categories) != 1:
                raise ConfigError(f"{path}: no category recorded for this mesh (no assets.json entry, no .npz); pass "
                                  "exactly one --category for it, or store it with `adfg-warp assets ingest`")
            category = categories[0]
        found.add(category)
        if category in categories:
            out.append(ObjectSource(name=path.stem, category=category, path=str(path)))
    if not out:
        where = Path(paths[0]).parent if paths else "the asset directory"
        raise AssetError(f"{where}: no asset of category {', '.join(categories)} (its assets are "
                         f"{', '.join(sorted(found)) or 'none'}); choose --category from those")
    return tuple(out)
