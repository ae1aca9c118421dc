"""Check a dataset file against its checksums and its journal; rebuild it or apply an update without ever writing
into the file that holds committed data (a new file is written, flushed, checked, then renamed over the old one).
"""

from __future__ import annotations

import os
import shutil
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from adfg_warp.dataset.integrity import (
    State,
    column_range,
    columns,
    create_progress,
    digest,
    layout,
    progress_arrays,
    read_unit,
    write_unit,
)
from adfg_warp.dataset.journal import Journal, fsync_dir, repack
from adfg_warp.dataset.schema import FORMAT_NAME, FORMAT_VERSION, MESH_FIELDS, OBJECT_FIELDS, schema_of, tail_shape
from adfg_warp.errors import DatasetError

READ_ERRORS = (OSError, KeyError, RuntimeError, ValueError, TypeError)
"""What h5py raises on a damaged file."""


def first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}"


def check_format(path: Path, f: h5py.File) -> None:
    if f.attrs.get("format") != FORMAT_NAME:
        raise DatasetError(f"{path}: not an adfg-warp grasp dataset (attribute 'format' is "
                           f"{f.attrs.get('format')!r}, expected {FORMAT_NAME!r})")
    if int(f.attrs.get("format_version", -1)) > FORMAT_VERSION:
        raise DatasetError(f"{path}: format_version {f.attrs['format_version']} is newer than this adfg-warp "
                           f"({FORMAT_VERSION}); upgrade adfg-warp")


def _plain(value):
    value = value.item() if isinstance(value, np.generic) else value
    return value.decode() if isinstance(value, bytes) else value


@dataclass
class Report:
    """What :func:`check` found. ``units`` are the committed units in file order."""

    path: Path
    error: str | None = None
    checksums: bool = True
    journal: bool = False
    units: list[int] = field(default_factory=list)
    damaged: dict[int, list[str]] = field(default_factory=dict)
    trailing: list[str] = field(default_factory=list)
    missing: list[int] = field(default_factory=list)
    unjournaled: list[int] = field(default_factory=list)
    bad_journal: list[int] = field(default_factory=list)
    attrs: list[str] = field(default_factory=list)
    pending_updates: int = 0

    @property
    def intact(self) -> bool:
        """Every committed unit reads back as written and nothing half-written is left."""
        return self.error is None and not self.damaged and not self.trailing and not self.attrs

    @property
    def clean(self) -> bool:
        return self.intact and not self.missing and not self.pending_updates

    def unrepairable(self) -> str | None:
        """Why a repair cannot restore everything, or None."""
        if self.error is not None and not self.journal:
            return f"{self.error}, and there is no journal to rebuild it from"
        lost = sorted(u for u in self.damaged if u in self.unjournaled or u in self.bad_journal)
        if lost:
            return (f"unit(s) {lost} are damaged and have no journal entry to rewrite them from (their grasps are "
                    "lost; `adfg-warp synth` with the same command into a new --out makes them again)")
        return None

    def lines(self) -> list[str]:
        out = []
        if self.error:
            out.append(f"file: {self.error}")
        if not self.checksums and self.error is None:
            out.append("no checksums (written before adfg-warp stored them): only the structure was checked")
        for u, cols in sorted(self.damaged.items()):
            out.append(f"unit {u}: damaged: {', '.join(cols)}")
        out += self.trailing + self.attrs
        if self.missing:
            out.append(f"units {self.missing}: in the journal, not yet in the file (a resume appends them)")
        if self.bad_journal:
            out.append(f"journal entries of units {self.bad_journal} cannot be read")
        if self.pending_updates:
            out.append(f"{self.pending_updates} journalled update(s) not yet in the file (opening it applies them)")
        return out

    def summary(self) -> dict:
        return {"file": str(self.path), "intact": self.intact, "clean": self.clean, "error": self.error,
                "checksums": self.checksums, "units": len(self.units), "damaged_units": sorted(self.damaged),
                "missing_units": self.missing, "pending_updates": self.pending_updates, "problems": self.lines(),
                "journal": self.journal}


def check(path: Path, journal: Journal) -> Report:
    """Read every committed unit back and compare it with its checksums and (when there is one) its journal entry."""
    header = journal.header() if journal.has_header() else None
    report = Report(path, journal=header is not None, pending_updates=len(journal.updates()))
    units_j = journal.units()
    if not path.exists():
        report.error = "missing"
    else:
        try:
            with h5py.File(path, "r") as f:
                check_format(path, f)
                _check_file(f, report, header, units_j, journal)
        except DatasetError:
            raise
        except READ_ERRORS as exc:
            report.error = f"cannot be read as a dataset ({first_line(exc)})"
            report.units, report.damaged = [], {}
    report.missing = sorted(set(units_j) - set(report.units))
    report.unjournaled = [u for u in report.units if u not in units_j]
    return report


def _tables(f: h5py.File, stops: np.ndarray) -> list[tuple[str, int]]:
    out = [(f"grasps/{n}", int(stops[0])) for n in f["grasps"]]
    out += [(f"objects/{n}", int(stops[1])) for n in OBJECT_FIELDS if n in f["objects"]]
    return out + [("objects/vertices", int(stops[2])), ("objects/faces", int(stops[3])),
                  ("objects/face_labels", int(stops[3]))]


def _check_file(f: h5py.File, report: Report, header: dict | None, units_j: dict, journal: Journal) -> None:
    prog = progress_arrays(f)
    uid, bounds, stored = prog["unit_id"], prog["bounds"], prog["digest"]
    report.units = [int(u) for u in uid]
    report.checksums = stored is not None
    damaged: dict[int, list[str]] = {}

    def flag(i: int, what: str) -> None:
        cols = damaged.setdefault(report.units[i], [])
        if what not in cols:
            cols.append(what)

    if prog["ragged"]:
        report.trailing.append(f"/progress: {prog['ragged']} row(s) of a commit that did not finish")
    prev = np.zeros(4, np.int64)
    for i in range(len(uid)):
        starts, stops = bounds[i, [0, 2, 4, 6]], bounds[i, [1, 3, 5, 7]]
        if np.any(starts != prev) or np.any(stops < starts):
            flag(i, "progress bookkeeping")
        prev = np.maximum(prev, stops)
    for name, stop in _tables(f, prev):
        length = f[name].shape[0]
        if length > stop:
            report.trailing.append(f"/{name}: {length - stop} row(s) beyond the last committed unit")
        for i in range(len(uid)):
            if column_range(name, bounds[i])[1] > length:
                flag(i, f"{name} (rows missing)")
    cols = prog["columns"] or columns(list(f["grasps"]))
    actual = np.zeros((len(uid), len(cols)), np.uint64)
    for j, col in enumerate(cols):
        if col not in f:
            continue  # raw_to_canonical in a file from before it was stored
        ds = f[col]
        row_bytes = max(1, ds.dtype.itemsize * int(np.prod(ds.shape[1:])))
        block, block_range = None, (0, 0)
        for i in range(len(uid)):
            a, b = column_range(col, bounds[i])
            if not (block_range[0] <= a and b <= block_range[1]):  # read blocks of ~64 MB, not unit by unit
                try:
                    block_range = (a, max(b, min(ds.shape[0], a + (1 << 26) // row_bytes)))
                    block = ds[block_range[0]:block_range[1]]
                except READ_ERRORS:
                    block, block_range = None, (0, 0)
            try:
                rows = block[a - block_range[0]:b - block_range[0]] if block is not None else ds[a:b]
                actual[i, j] = digest(rows)
            except READ_ERRORS as exc:
                flag(i, f"{col} (unreadable: {first_line(exc)})")
            if stored is not None and actual[i, j] != stored[i, j]:
                flag(i, col)
    if header is not None:
        for key, value in header.items():
            if key != "complete" and _plain(f.attrs.get(key)) != value:
                report.attrs.append(f"root attribute {key!r} differs from the journal's header")
    if units_j:
        _compare_journal(f, report, header or dict(f.attrs), units_j, journal, cols, actual, bounds, flag)
    report.damaged = damaged


def _compare_journal(f, report, attrs, units_j, journal, cols, actual, bounds, flag) -> None:
    gfields, dims = schema_of(attrs)
    state = State()
    try:
        names = [n.decode() for n in f["objects/name"][:]]
    except READ_ERRORS:
        names = []
    for i, u in enumerate(report.units):
        rows = None
        if u in units_j:
            try:
                rows = layout(u, journal.load_unit(u), gfields, dims, state)
            except (OSError, ValueError, KeyError, zipfile.BadZipFile, DatasetError):
                report.bad_journal.append(u)
        if rows is None:  # advance past a unit the journal cannot describe, as the file records it
            o0, o1 = int(bounds[i, 2]), int(bounds[i, 3])
            state.names.update({n: o0 + k for k, n in enumerate(names[o0:o1])})
            state.stops = bounds[i, [1, 3, 5, 7]].copy()
            continue
        if np.any(rows.bounds != bounds[i]):
            flag(i, "progress bookkeeping (differs from the journal)")
        expected = rows.digests(cols)
        for j in np.flatnonzero(expected != actual[i]):
            if cols[j] in f:
                flag(i, cols[j])


def create_file(path: Path, attrs: dict) -> None:
    """An empty dataset with these root attributes at ``path`` (overwritten)."""
    gfields, dims = schema_of(attrs)
    with h5py.File(path, "w") as f:
        f.attrs.update(attrs)
        _create_table(f.create_group("grasps"), gfields, dims)
        objects = f.create_group("objects")
        _create_table(objects, OBJECT_FIELDS, dims)
        for name, (dtype, width) in MESH_FIELDS.items():
            shape, chunks = ((0,), (16384,)) if width is None else ((0, width), (8192, width))
            objects.create_dataset(name, shape=shape, maxshape=(None, *shape[1:]), dtype=dtype, chunks=chunks,
                                   compression="gzip")
        create_progress(f, gfields)


def _create_table(group: h5py.Group, fields: dict, dims: dict[str, int]) -> None:
    for name, f in fields.items():
        tail = tail_shape(f, dims)
        chunk_rows = max(1, min(4096, (1 << 16) // max(1, int(np.prod(tail)) if tail else 1)))
        ds = group.create_dataset(name, shape=(0, *tail), maxshape=(None, *tail), dtype=f.dtype,
                                  chunks=(chunk_rows, *tail), compression="gzip", compression_opts=4,
                                  fillvalue=f.fill if np.ndim(f.fill) == 0 else 0)
        ds.attrs["doc"] = f.doc


def replace_durably(tmp: Path, path: Path) -> None:
    """fsync ``tmp``, rename it over ``path``, fsync the directory."""
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    fsync_dir(path.parent)


def rebuild(path: Path, journal: Journal, report: Report, *, set_attrs: dict | None = None) -> None:
    """Write the dataset anew from its intact units and its journal, then rename it over ``path``."""
    problem = report.unrepairable()
    if problem:
        raise DatasetError(f"{path}: {problem}; nothing was changed (details: `adfg-warp dataset verify {path}`)")
    units_j = {u: p for u, p in journal.units().items() if u not in report.bad_journal}
    src = h5py.File(path, "r") if report.error is None else None
    try:
        attrs = journal.header() if journal.has_header() else {k: _plain(v) for k, v in src.attrs.items()}
        attrs["complete"] = bool(src.attrs.get("complete", False)) if src is not None else False
        attrs.update(set_attrs or {})
        gfields, dims = schema_of(attrs)
        tmp = path.with_name(path.name + ".tmp")
        create_file(tmp, attrs)
        with h5py.File(tmp, "a") as dst:
            state = State()
            prog = progress_arrays(src) if src is not None else None
            for i, u in enumerate(report.units):
                if u in units_j:
                    rows = layout(u, journal.load_unit(u), gfields, dims, state)
                else:  # intact (unrepairable() said so): copy it as stored
                    rows = read_unit(src, u, prog["bounds"][i], prog["synthesized"][i])
                    if "raw_to_canonical" not in rows.objects:
                        rows.objects["raw_to_canonical"] = np.tile(np.eye(4), (len(rows.objects["name"]), 1, 1))
                    if np.any(rows.bounds[[0, 2, 4, 6]] != state.stops):
                        raise DatasetError(f"{path}: unit {u} cannot be kept in place after the repair of the units "
                                           "before it; nothing was changed")
                    state.names.update({n.decode(): int(rows.bounds[2]) + k
                                        for k, n in enumerate(rows.objects["name"])})
                    state.stops = rows.bounds[[1, 3, 5, 7]].copy()
                write_unit(dst, rows)
            for u in sorted(set(units_j) - set(report.units)):
                write_unit(dst, layout(u, journal.load_unit(u), gfields, dims, state))
    finally:
        if src is not None:
            src.close()
    replace_durably(tmp, path)


def units_of_rows(bounds: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Index (into ``/progress``) of the unit owning each grasp row."""
    return np.searchsorted(bounds[:, 1], rows, side="right")


def apply_update(path: Path, journal: Journal, rows: np.ndarray, values: dict[str, np.ndarray]) -> None:
    """Write ``values`` into grasp ``rows`` of a copy of the file (and of the journal's units), then rename it over
    the file: a kill at any instant leaves the old or the new file whole, and the update journalled."""
    order = np.argsort(rows)
    rows = rows[order]
    values = {k: v[order] for k, v in values.items()}
    with h5py.File(path, "r") as f:
        prog = progress_arrays(f)
        dtypes = {n: f["grasps"][n].dtype for n in values}
        fills = {n: f["grasps"][n].fillvalue for n in values}
    bounds, owner = prog["bounds"], units_of_rows(prog["bounds"], rows)
    units_j = journal.units()
    for i in np.unique(owner):
        u = int(prog["unit_id"][i])
        if u not in units_j:
            continue
        unit = journal.load_unit(u)
        sel, count = owner == i, int(bounds[i, 1] - bounds[i, 0])
        for name, v in values.items():
            old = unit["grasps"].get(name)
            col = (np.full((count, *v.shape[1:]), fills[name], dtypes[name]) if old is None
                   else np.asarray(old).astype(dtypes[name], copy=True))
            col[rows[sel] - bounds[i, 0]] = v[sel]
            unit["grasps"][name] = col
        journal.write_unit(u, repack(unit))
    tmp = path.with_name(path.name + ".tmp")
    shutil.copyfile(path, tmp)
    touched = np.unique(owner)
    with h5py.File(tmp, "a") as f:
        for name, v in values.items():
            ds = f["grasps"][name]
            ds[rows] = v.astype(ds.dtype, copy=False)
        if prog["digest"] is not None:
            cols = prog["columns"]
            for i in touched:
                a, b = int(bounds[i, 0]), int(bounds[i, 1])
                for name in values:
                    f["progress/digest"][i, cols.index(f"grasps/{name}")] = digest(f["grasps"][name][a:b])
    with h5py.File(tmp, "r") as f:  # the new file reads back as its checksums say before it replaces the old one
        if prog["digest"] is not None:
            stored = f["progress/digest"][:]
            for i in touched:
                a, b = int(bounds[i, 0]), int(bounds[i, 1])
                for name in values:
                    j = prog["columns"].index(f"grasps/{name}")
                    if digest(f["grasps"][name][a:b]) != stored[i, j]:
                        raise DatasetError(f"{tmp}: update of {name} did not read back; {path} is unchanged")
    replace_durably(tmp, path)


def plain_attrs(f: h5py.File) -> dict:
    return {k: _plain(v) for k, v in f.attrs.items()}

