"""The write-ahead journal of a dataset, ``FILE.parts/``: what the HDF5 file must hold, in files that are complete or
absent (written under a temporary name, flushed to disk, then renamed).

Entries: ``header.npz`` (the root attributes a run started with), ``unit_<id>.npz`` (one committed work unit: its
grasp rows, the objects it introduced and how many grasps it synthesized) and ``update_<seq>.npz`` (one in-place
change of grasp fields, e.g. a batch of validation results, not yet in the HDF5 file). A ``.npz`` is a zip archive
with a CRC-32 per member, so a damaged entry fails to load instead of loading wrong values.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np

_UNIT_FILE = re.compile(r"unit_(\d+)\.npz")
_UPDATE_FILE = re.compile(r"update_(\d+)\.npz")


def write_atomic(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez`` to ``path`` so that ``path`` is either absent, the old file or the whole new one."""
    tmp = path.with_name(path.name[: -len(".npz")] + ".tmp.npz")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    fsync_dir(path.parent)


def fsync_dir(path: Path) -> None:
    """Make a rename in ``path`` durable."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class Journal:
    """The ``FILE.parts`` directory of one dataset."""

    def __init__(self, dataset: Path):
        self.dir = dataset.with_name(dataset.name + ".parts")
        self.done = dataset.with_name(dataset.name + ".parts.done")

    def exists(self) -> bool:
        return self.dir.is_dir()

    def has_header(self) -> bool:
        return (self.dir / "header.npz").exists()

    def write_header(self, attrs: dict) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        write_atomic(self.dir / "header.npz", {"attrs": np.asarray(json.dumps(attrs))})

    def header(self) -> dict | None:
        path = self.dir / "header.npz"
        if not path.exists():
            return None
        with np.load(path) as data:
            return json.loads(str(data["attrs"]))

    def units(self) -> dict[int, Path]:
        """Unit id -> entry (half-written ``*.tmp.npz`` files never match)."""
        return self._entries(_UNIT_FILE)

    def updates(self) -> list[Path]:
        """Pending updates in the order they were made."""
        return [p for _, p in sorted(self._entries(_UPDATE_FILE).items())]

    def _entries(self, pattern: re.Pattern) -> dict[int, Path]:
        if not self.dir.is_dir():
            return {}
        out = {}
        for part in self.dir.iterdir():
            m = pattern.fullmatch(part.name)
            if m:
                out[int(m.group(1))] = part
        return out

    def unit_path(self, unit_id: int) -> Path:
        return self.dir / f"unit_{unit_id:08d}.npz"

    def write_unit(self, unit_id: int, packed: dict[str, np.ndarray]) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        write_atomic(self.unit_path(unit_id), packed)

    def load_unit(self, unit_id: int) -> dict:
        with np.load(self.unit_path(unit_id), allow_pickle=False) as data:
            return unpack({k: data[k] for k in data.files})

    def write_update(self, rows: np.ndarray, values: dict[str, np.ndarray]) -> Path:
        self.dir.mkdir(parents=True, exist_ok=True)
        known = self._entries(_UPDATE_FILE)
        path = self.dir / f"update_{max(known, default=-1) + 1:08d}.npz"
        arrays = {"rows": np.asarray(rows, np.int64), **{f"v__{k}": np.asarray(v) for k, v in values.items()}}
        write_atomic(path, arrays)
        return path

    @staticmethod
    def load_update(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        with np.load(path, allow_pickle=False) as data:
            return data["rows"], {k[3:]: data[k] for k in data.files if k.startswith("v__")}

    def remove_if_empty(self) -> None:
        """Drop a directory that holds no header, unit or update (an update journal of a complete file)."""
        if self.dir.is_dir() and not self.has_header() and not self.units() and not self.updates():
            shutil.rmtree(self.dir, ignore_errors=True)

    def delete(self) -> None:
        """Remove the journal: one atomic rename, then the files (a kill in between leaves ``.parts.done``)."""
        if self.dir.is_dir():
            if self.done.exists():
                shutil.rmtree(self.done)
            os.replace(self.dir, self.done)
        if self.done.exists():
            shutil.rmtree(self.done)


def as_text(value) -> str:
    """A str of a str, bytes or one-element array of either."""
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray):
        return as_text(value.item())
    return str(value)


def pack(grasps: dict[str, np.ndarray], objects: list[dict], synthesized: np.ndarray | None) -> dict[str, np.ndarray]:
    """A unit as flat arrays for ``np.savez`` (strings as bytes, so no pickle is needed to load it)."""
    packed = {f"g__{k}": np.asarray(v) if k != "object_name" else np.asarray([str(n).encode() for n in v])
              for k, v in grasps.items()}
    packed["object_count"] = np.asarray(len(objects))
    if synthesized is not None:
        packed["synthesized"] = np.asarray(synthesized, np.int64)
    for i, o in enumerate(objects):
        for k, v in o.items():
            if v is None:
                continue
            arr = np.asarray(v)
            if arr.dtype.kind in "US":
                arr = np.asarray(as_text(v).encode())
            packed[f"o{i}__{k}"] = arr
    return packed


def unpack(data: dict) -> dict:
    """The inverse of :func:`pack`: ``{"grasps": {...}, "objects": [...], "synthesized": counts or None}``."""
    grasps = {k[3:]: data[k] for k in data if k.startswith("g__")}
    if "object_name" in grasps:
        grasps["object_name"] = [as_text(n) for n in grasps["object_name"]]
    objects = []
    for i in range(int(data["object_count"])):
        prefix = f"o{i}__"
        objects.append({k[len(prefix):]: (v.item() if v.dtype.kind == "S" else v)
                        for k, v in data.items() if k.startswith(prefix)})
    return {"grasps": grasps, "objects": objects, "synthesized": data.get("synthesized")}


def repack(unit: dict) -> dict[str, np.ndarray]:
    """:func:`pack` of an unpacked unit (after editing its grasp fields)."""
    return pack(unit["grasps"], unit["objects"], unit["synthesized"])
