"""The HDF5 grasp dataset: crash-safe, checksummed, resumable appends, reads and journalled updates.

Layout (``docs/dataset.md`` documents every field)::

    /                      attrs: format, format_version, hand, hand_spec (YAML text), joint_names, dof_names,
                                  config (JSON), plan_hash, git_rev, created, complete
    /objects/<field>       one row per object (mesh stored once, in its canonical frame, CSR over vertices/faces)
    /grasps/<field>        one row per grasp; resizable, chunked, gzip-compressed
    /progress/             one row per committed work unit: unit_id, bounds (its row ranges), synthesized (counts),
                           digest (a checksum of every column of the rows it wrote)

Crash safety (docs/dataset.md, "Crash safety"). HDF5 is not journalled: a process killed inside a write can damage
rows committed long before (a compressed chunk is rewritten whole) or the file's own structures. So:

- a work unit is journalled first (``<file>.parts/unit_<id>.npz``, written whole or not at all), then appended;
- opening a file that has a journal checks every unit against its checksum and its journal entry; a half-written,
  damaged or missing unit makes the store rebuild the file from its intact units and the journal (a new file,
  renamed over the old one); the journal is deleted only after the complete file has been checked;
- once the journal is gone, the file is never written in place again: an update (``validate``'s results) is
  journalled, written into a copy, checked and renamed over the file;
- one writer at a time (``lock.py``); a second gets one clear error and changes nothing.
"""

from __future__ import annotations

import datetime as _dt
import json
import shutil
import subprocess
from collections.abc import Iterable
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from adfg_warp.dataset import lock
from adfg_warp.dataset.integrity import State, layout, synth_counts, write_unit
from adfg_warp.dataset.journal import Journal, pack, unpack
from adfg_warp.dataset.schema import (  # noqa: F401  (re-exported: the schema's historical home)
    FORMAT_NAME,
    FORMAT_VERSION,
    OBJECT_FIELDS,
    REJECT_REASONS,
    Field,
    grasp_fields,
    schema_of,
)
from adfg_warp.dataset.verify import (
    READ_ERRORS,
    Report,
    apply_update,
    check,
    check_format,
    create_file,
    first_line,
    rebuild,
    replace_durably,
)
from adfg_warp.errors import DatasetError


def _git_rev() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() if out.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


class GraspStore:
    """A grasp dataset on disk. Use :meth:`create` for a new file or :meth:`open` for an existing one.

    Writers call :meth:`commit_unit` once per finished work unit and :meth:`mark_complete` at the end, or
    :meth:`update_grasps`; the first write takes the file's writer lock, held until :meth:`close` (or the process
    ends). Readers use :meth:`read_grasps`, :meth:`read_objects`, :meth:`object_mesh`.
    """

    def __init__(self, path: Path):
        self.path = Path(path)
        self._journal = Journal(self.path)
        self.journal = self._journal.dir
        """The journal directory ``<file>.parts``."""
        self._locked = False

    # ----------------------------------------------------------------- creation / opening / locking
    @classmethod
    def create(cls, path: str | Path, *, hand: str, hand_spec: str, joint_names: list[str], dof_names: list[str],
               functional_fingers: list[str], loss_terms: list[str], scale_count: int, config: dict,
               plan_hash: str, overwrite: bool = False) -> GraspStore:
        """A new, empty dataset (this store holds its writer lock); refuses to replace a file unless ``overwrite``."""
        store = cls(Path(path))
        store._hold()
        try:
            if store.path.exists() and not overwrite:
                raise DatasetError(f"{store.path}: exists; resume with the same command, or pass --overwrite")
            store._journal.delete()
            attrs = {
                "format": FORMAT_NAME, "format_version": FORMAT_VERSION, "hand": hand, "hand_spec": hand_spec,
                "joint_names": json.dumps(list(joint_names)), "dof_names": json.dumps(list(dof_names)),
                "functional_fingers": json.dumps(list(functional_fingers)),
                "loss_terms": json.dumps(list(loss_terms)), "reject_reasons": json.dumps(list(REJECT_REASONS)),
                "scale_count": int(scale_count), "config": json.dumps(config, sort_keys=True, default=str),
                "plan_hash": plan_hash, "git_rev": _git_rev(), "created": _dt.datetime.now(_dt.UTC).isoformat(),
                "complete": False,
            }
            store._journal.write_header(attrs)
            tmp = store.path.with_name(store.path.name + ".tmp")
            create_file(tmp, attrs)
            replace_durably(tmp, store.path)
        except BaseException:
            store.close()
            raise
        return store

    @classmethod
    def open(cls, path: str | Path, *, write: bool = False) -> GraspStore:
        """An existing dataset, checked and repaired from its journal if a previous run was killed mid-write.

        ``write``: take the writer lock now (a second writer fails here, before any work, with one clear error)."""
        store = cls(Path(path))
        if not store.path.exists() and not store._journal.has_header():
            raise DatasetError(f"{store.path}: no such dataset; create it with `adfg-warp synth --out {store.path}`")
        if write:
            store._hold()
        try:
            store._recover()
        except BaseException:
            store.close()
            raise
        return store

    def _hold(self) -> None:
        if not self._locked:
            lock.acquire(self.path)
            self._locked = True

    def close(self) -> None:
        """Release the writer lock (if this store holds it). Reads still work afterwards."""
        if self._locked:
            self._locked = False
            lock.release(self.path)

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown
            pass

    @contextmanager
    def _writing(self):
        """The writer lock for one operation: this store's own when it holds one, else taken and given back."""
        held = self._locked
        self._hold()
        try:
            yield
        finally:
            if not held:
                self.close()

    def _recover(self) -> None:
        if self._journal.done.exists():  # a run killed while deleting its verified journal
            with self._writing():
                self._journal.delete()
        if not self._journal.exists():
            with self._read() as f:  # no journal: the file is complete and was checked before its journal went
                check_format(self.path, f)
            return
        with self._writing():
            self._fix(check(self.path, self._journal))

    def _fix(self, report: Report, *, set_attrs: dict | None = None) -> None:
        """Make the file what its journal says: rebuild it, or append the units it lacks; then apply updates."""
        if not report.intact or (report.missing and report.unjournaled):
            rebuild(self.path, self._journal, report, set_attrs=set_attrs)
        elif report.missing:  # the file is whole and the journal holds all of it: appending in place is safe
            with h5py.File(self.path, "a") as f:
                attrs = dict(f.attrs)
                gfields, dims = schema_of(attrs)
                state = _state(f)
                for u in report.missing:
                    write_unit(f, layout(u, self._journal.load_unit(u), gfields, dims, state))
                f.flush()
        for entry in self._journal.updates():
            rows, values = self._journal.load_update(entry)
            apply_update(self.path, self._journal, rows, values)
            entry.unlink()
        self._journal.remove_if_empty()

    @contextmanager
    def _read(self):
        """The file open for reading (shared lock; a damaged file is one clear error, not a traceback)."""
        with lock.reading(self.path):
            try:
                f = h5py.File(self.path, "r")
            except READ_ERRORS as exc:
                raise DatasetError(f"{self.path}: cannot be read ({first_line(exc)}); check it with "
                                   f"`adfg-warp dataset verify {self.path}`") from None
            try:
                yield f
            except READ_ERRORS as exc:
                raise DatasetError(f"{self.path}: damaged ({first_line(exc)}); check it with "
                                   f"`adfg-warp dataset verify {self.path}`") from None
            finally:
                f.close()

    # ----------------------------------------------------------------- integrity
    def verify(self) -> Report:
        """Check every unit against its checksums and the journal; changes nothing."""
        with lock.reading(self.path):
            return check(self.path, self._journal)

    def repair(self) -> tuple[Report, Report]:
        """Rewrite damaged or missing units from the journal; ``(before, after)`` reports. Raises (changing
        nothing) when something cannot be restored."""
        with self._writing():
            before = check(self.path, self._journal)
            if not before.clean:
                self._fix(before)
            return before, check(self.path, self._journal)

    # ----------------------------------------------------------------- writing
    def committed_units(self) -> set[int]:
        """Ids of the work units already in the dataset."""
        with self._read() as f:
            return set(int(u) for u in f["progress/unit_id"][:])

    def commit_unit(self, unit_id: int, grasps: dict[str, np.ndarray], objects: list[dict] | None = None, *,
                    synthesized: np.ndarray | None = None) -> None:
        """Journal, then append one finished work unit: its new objects (dicts of OBJECT_FIELDS + ``vertices``,
        ``faces``, ``face_labels``) and its grasp rows (a dict of ``/grasps`` fields; missing fields get fill
        values). Grasps name their object by ``grasps["object_name"]`` (str array) instead of ``object_index``;
        the row is resolved when the unit is appended, so a rebuild from the journal gives the same rows.
        ``synthesized``: the reject masks of every grasp the unit made, stored or not (for ``dataset stats``)."""
        self._hold()
        if not self._journal.has_header():
            raise DatasetError(f"{self.path}: has no journal ({self.journal}: the file was completed, or the folder "
                               "was removed); appending would put its committed units at risk: write to a new --out")
        packed = pack(grasps, objects or [], synth_counts(synthesized))
        with h5py.File(self.path, "a") as f:
            if unit_id in set(f["progress/unit_id"][:].tolist()):
                raise DatasetError(f"{self.path}: unit {unit_id} is already in the dataset")
            attrs = dict(f.attrs)
            gfields, dims = schema_of(attrs)
            try:  # bad input raises before anything is written
                rows = layout(unit_id, unpack(packed), gfields, dims, _state(f))
            except DatasetError as exc:
                raise DatasetError(f"{self.path}: {exc}") from None
            self._journal.write_unit(unit_id, packed)
            write_unit(f, rows)
            f.flush()

    def mark_complete(self) -> None:
        """Flag the dataset complete, check every unit against the journal, then delete the journal."""
        self._hold()
        if not self._journal.has_header():  # nothing journals the file: never write into it in place
            if not self.attrs().get("complete"):
                tmp = self.path.with_name(self.path.name + ".tmp")
                shutil.copyfile(self.path, tmp)
                with h5py.File(tmp, "a") as f:
                    f.attrs["complete"] = True
                replace_durably(tmp, self.path)
            return
        try:
            with h5py.File(self.path, "a") as f:
                f.attrs["complete"] = True
                f.flush()
        except READ_ERRORS:
            pass  # a damaged file: the check below finds it and the journal rebuilds it
        report = check(self.path, self._journal)
        if not report.clean:
            self._fix(report, set_attrs={"complete": True})
            report = check(self.path, self._journal)
            if not report.clean:
                raise DatasetError(f"{self.path}: does not match its journal after a rebuild ({report.lines()[0]}); "
                                   f"the journal {self.journal} is kept")
        self._journal.delete()

    def update_grasps(self, rows: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Write ``values`` (dict of /grasps fields) into the given rows (used by ``validate``): journalled, written
        into a copy of the file, checked, renamed over it."""
        self._hold()
        rows = np.asarray(rows, dtype=np.int64).reshape(-1)
        values = {k: np.asarray(v) for k, v in values.items()}
        with self._read() as f:
            g, total = f["grasps"], int(f["grasps/q"].shape[0])
            for name, v in values.items():
                if name not in g or name == "object_index":
                    raise DatasetError(f"{self.path}: cannot update grasp field {name!r}; updatable: "
                                       f"{sorted(set(g) - {'object_index'})}")
                if v.shape != (len(rows), *g[name].shape[1:]):
                    raise DatasetError(f"{self.path}: update of {name} has shape {v.shape}, expected "
                                       f"{(len(rows), *g[name].shape[1:])}")
        if len(rows) and (rows.min() < 0 or rows.max() >= total or len(np.unique(rows)) != len(rows)):
            raise DatasetError(f"{self.path}: update rows must be distinct and in 0..{total - 1}")
        if not len(rows) or not values:
            return
        entry = self._journal.write_update(rows, values)
        apply_update(self.path, self._journal, rows, values)
        entry.unlink()
        self._journal.remove_if_empty()

    # ----------------------------------------------------------------- reading
    def attrs(self) -> dict[str, Any]:
        """Root attributes, JSON fields decoded."""
        with self._read() as f:
            out = dict(f.attrs)
        for key in ("joint_names", "dof_names", "functional_fingers", "loss_terms", "reject_reasons", "config"):
            if key in out:
                out[key] = json.loads(out[key])
        return out

    def grasp_count(self) -> int:
        with self._read() as f:
            return int(f["grasps/q"].shape[0])

    def read_grasps(self, fields: Iterable[str] | None = None, rows: slice | np.ndarray | None = None) -> dict:
        """Dict of /grasps fields (all when ``fields`` is None), restricted to ``rows``."""
        with self._read() as f:
            g = f["grasps"]
            names = list(g) if fields is None else list(fields)
            missing = [n for n in names if n not in g]
            if missing:
                raise DatasetError(f"{self.path}: no grasp field(s) {missing}; known: {sorted(g)}")
            sel = slice(None) if rows is None else rows
            if isinstance(sel, np.ndarray):
                order = np.argsort(sel)
                inv = np.empty_like(order)
                inv[order] = np.arange(len(order))
                return {n: g[n][np.sort(sel)][inv] for n in names}
            return {n: g[n][sel] for n in names}

    def read_objects(self) -> dict[str, np.ndarray]:
        """Dict of /objects per-object fields (strings decoded; ``raw_to_canonical`` identity in older files)."""
        with self._read() as f:
            o = f["objects"]
            out = {n: o[n][:] for n in OBJECT_FIELDS if n in o}
        if "raw_to_canonical" not in out:
            out["raw_to_canonical"] = np.tile(np.eye(4), (len(out["name"]), 1, 1))
        for n in ("name", "category", "source", "file_hash"):
            out[n] = np.array([s.decode() for s in out[n]], dtype=object)
        return out

    def read_progress(self) -> dict[str, np.ndarray]:
        """``/progress`` of the committed units: ``unit_id``, ``bounds`` and ``synthesized`` (−1 where unknown)."""
        from adfg_warp.dataset.integrity import progress_arrays

        with self._read() as f:
            p = progress_arrays(f)
        return {k: p[k] for k in ("unit_id", "bounds", "synthesized")}

    def object_mesh(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(vertices [V,3] m, faces [F,3], face_labels [F]) of object ``index`` as stored (canonical frame)."""
        with self._read() as f:
            o = f["objects"]
            if not 0 <= index < o["name"].shape[0]:
                raise DatasetError(f"{self.path}: no object {index} (dataset has {o['name'].shape[0]})")
            vs, vc = int(o["vertex_start"][index]), int(o["vertex_count"][index])
            fs, fc = int(o["face_start"][index]), int(o["face_count"][index])
            return o["vertices"][vs:vs + vc], o["faces"][fs:fs + fc], o["face_labels"][fs:fs + fc]


def _state(f: h5py.File) -> State:
    """Where the next unit of a consistent file goes."""
    names = {n.decode(): i for i, n in enumerate(f["objects/name"][:])}
    stops = np.array([f["grasps/q"].shape[0], f["objects/name"].shape[0], f["objects/vertices"].shape[0],
                      f["objects/faces"].shape[0]], np.int64)
    return State(names, stops)
