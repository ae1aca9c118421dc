"""The HDF5 grasp dataset: schema, crash-safe resumable appends, reads and in-place validation updates.

Layout (``docs/dataset.md`` documents every field)::

    /                      attrs: format, format_version, hand, hand_spec (YAML text), joint_names, dof_names,
                                  config (JSON), plan_hash, git_rev, created, complete
    /objects/<field>       one row per object (mesh stored once, in its canonical frame, CSR over vertices/faces)
    /grasps/<field>        one row per grasp; resizable, chunked, gzip-compressed
    /progress/unit_id      one row per committed work unit, with the grasp rows it owns (row_start, row_stop)

Crash safety. HDF5 is not journaled: a process killed inside an HDF5 write can leave the file unreadable. So every
finished work unit is first written to ``<file>.parts/unit_<id>.npz`` (temporary name, then ``os.replace``: atomic),
then appended to the HDF5 file, which is flushed and closed. On resume the store keeps only rows covered by
``/progress`` (a unit whose rows were written but not committed is rolled back), re-appends journalled units that are
missing, and rebuilds the whole file from the journal when the HDF5 file cannot be opened. The journal is deleted
once a run marks the file complete. A unit is therefore either in the dataset exactly once or not at all.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import re
import shutil
import subprocess
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from adfg_warp.errors import DatasetError

FORMAT_NAME = "adfg-warp-grasps"
FORMAT_VERSION = 1

# Reject-reason bits of /grasps/reject_mask (0 = accepted).
_UNIT_FILE = re.compile(r"unit_(\d+)\.npz")

REJECT_REASONS = ("d_g", "d_f", "d_ip", "d_sp", "non_finite")
"""Names of the filter bits, bit i = 1 << i."""


@dataclass(frozen=True)
class Field:
    """One per-row dataset: dtype, trailing shape (may name a dimension), fill value, docstring."""

    dtype: str
    tail: tuple = ()
    fill: Any = 0
    doc: str = ""


def grasp_fields(dof_count: int, joint_count: int) -> dict[str, Field]:
    """The ``/grasps`` schema for a hand with ``dof_count`` parameters and ``joint_count`` named joints."""
    return {
        "q": Field("f4", (9 + dof_count,), 0.0, "grasp parameters [translation m, 6-D rotation, dof rad] (conventions)"),
        "wrist_translation": Field("f4", (3,), 0.0, "wrist position in the object's canonical frame [m]"),
        "wrist_quat": Field("f4", (4,), 0.0, "wrist orientation, quaternion (x, y, z, w)"),
        "joint_angles": Field("f4", (joint_count,), 0.0, "all named movable joints [rad], order = attr joint_names"),
        "object_index": Field("i4", (), -1, "row in /objects"),
        "scale_index": Field("i2", (), -1, "index of the object scale (0..scale_count-1)"),
        "object_scale": Field("f4", (), 0.0, "OBB max extent of the object at this scale [m]"),
        "scale_factor": Field("f4", (), 0.0, "factor applied to the stored /objects mesh for this scale"),
        "unit_id": Field("i4", (), -1, "work unit that produced the grasp (resume bookkeeping)"),
        "init_option": Field("i2", (), -1, "initialization variant (functional finger / thumb GF option index)"),
        "functional_finger": Field("i2", (), -1, "index into attr functional_fingers of the finger used for d_f"),
        "d_g": Field("f4", (), np.nan, "grasp-part distance [m]: mean over A_H_G of nearest A_O_G point distance"),
        "d_f": Field("f4", (), np.nan, "functional distance [m]: mean over A_H_F of nearest A_O_F distance"),
        "d_ip": Field("f4", (), np.nan, "max depth of hand surface points inside the object [m] (exact mesh query)"),
        "d_sp": Field("f4", (), np.nan, "max depth between different hand parts [m]"),
        "loss": Field("f4", (), np.nan, "final total loss"),
        "loss_terms": Field("f4", ("term_count",), np.nan, "final weighted loss terms, order = attr loss_terms"),
        "steps": Field("i4", (), 0, "optimization steps taken"),
        "accepted": Field("?", (), False, "passed every synthesis filter"),
        "reject_mask": Field("u1", (), 0, "bit i set = failed filter REJECT_REASONS[i]"),
        "validated": Field("?", (), False, "the six-axis test has run on this grasp"),
        "valid_success": Field("?", (), False, "held through all six force phases"),
        "valid_func_success": Field("?", (), False, "held and the functional finger pressed the functional part"),
        "valid_displacement": Field("f4", (6,), np.nan, "object displacement at the end of each phase [m]"),
        "valid_rotation": Field("f4", (6,), np.nan, "object rotation at the end of each phase [rad]"),
        "valid_func_force": Field("f4", (), np.nan, "functional finger contact force on the functional part [N]"),
    }


OBJECT_FIELDS = {
    "name": Field("S64", (), b"", "object id"),
    "category": Field("S32", (), b"", "category"),
    "source": Field("S256", (), b"", "'procedural' or the ingested file path"),
    "seed": Field("i8", (), -1, "generator seed (-1 for ingested meshes)"),
    "file_hash": Field("S64", (), b"", "sha256 of the ingested file ('' for procedural)"),
    "extent": Field("f4", (), 0.0, "OBB max extent of the stored mesh [m]"),
    "scale_sizes": Field("f4", ("scale_count",), 0.0, "OBB max extent at each scale [m]"),
    "vertex_start": Field("i8", (), 0, "first row of /objects/vertices"),
    "vertex_count": Field("i8", (), 0, "vertex count"),
    "face_start": Field("i8", (), 0, "first row of /objects/faces"),
    "face_count": Field("i8", (), 0, "face count"),
}
"""The ``/objects`` schema; meshes live in ``/objects/vertices`` [V, 3] f4, ``faces`` [F, 3] i4 (object-local
indices), ``face_labels`` [F] i1 (PartLabel)."""


def _git_rev() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() if out.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


def _resolve_tail(tail: tuple, dims: dict[str, int]) -> tuple:
    return tuple(dims[d] if isinstance(d, str) else d for d in tail)


def _create_table(group: h5py.Group, fields: dict[str, Field], dims: dict[str, int]) -> None:
    for name, f in fields.items():
        tail = _resolve_tail(f.tail, dims)
        chunk_rows = max(1, min(4096, (1 << 16) // max(1, int(np.prod(tail)) if tail else 1)))
        ds = group.create_dataset(name, shape=(0, *tail), maxshape=(None, *tail), dtype=f.dtype,
                                  chunks=(chunk_rows, *tail), compression="gzip", compression_opts=4,
                                  fillvalue=f.fill)
        ds.attrs["doc"] = f.doc


def _append(ds: h5py.Dataset, values: np.ndarray) -> None:
    start = ds.shape[0]
    ds.resize(start + len(values), axis=0)
    ds[start:] = values


class GraspStore:
    """A grasp dataset on disk. Use :meth:`create` for a new file or :meth:`open` for an existing one.

    Writers call :meth:`commit_unit` once per finished work unit; readers use :meth:`read_grasps`,
    :meth:`read_objects`, :meth:`object_mesh`.
    """

    def __init__(self, path: Path):
        self.path = Path(path)
        self.journal = self.path.with_name(self.path.name + ".parts")

    # ----------------------------------------------------------------- creation / opening
    @classmethod
    def create(cls, path: str | Path, *, hand: str, hand_spec: str, joint_names: list[str], dof_names: list[str],
               functional_fingers: list[str], loss_terms: list[str], scale_count: int, config: dict,
               plan_hash: str, overwrite: bool = False) -> GraspStore:
        """A new, empty dataset; refuses to replace an existing file unless ``overwrite``."""
        store = cls(Path(path))
        if store.path.exists() and not overwrite:
            raise DatasetError(f"{store.path}: exists; resume with the same command, or pass --overwrite")
        if store.journal.exists():
            shutil.rmtree(store.journal)
        store.path.parent.mkdir(parents=True, exist_ok=True)
        attrs = {
            "format": FORMAT_NAME, "format_version": FORMAT_VERSION, "hand": hand, "hand_spec": hand_spec,
            "joint_names": json.dumps(list(joint_names)), "dof_names": json.dumps(list(dof_names)),
            "functional_fingers": json.dumps(list(functional_fingers)), "loss_terms": json.dumps(list(loss_terms)),
            "reject_reasons": json.dumps(list(REJECT_REASONS)), "scale_count": int(scale_count),
            "config": json.dumps(config, sort_keys=True, default=str), "plan_hash": plan_hash,
            "git_rev": _git_rev(), "created": _dt.datetime.now(_dt.UTC).isoformat(), "complete": False,
        }
        store.journal.mkdir(parents=True)
        np.savez(store.journal / "header.npz", attrs=json.dumps(attrs))
        store._init_file(attrs)
        return store

    def _init_file(self, attrs: dict) -> None:
        tmp = self.path.with_name(self.path.name + ".tmp")
        with h5py.File(tmp, "w") as f:
            f.attrs.update(attrs)
            dims = {"term_count": len(json.loads(attrs["loss_terms"])), "scale_count": int(attrs["scale_count"])}
            dof = len(json.loads(attrs["dof_names"]))
            joints = len(json.loads(attrs["joint_names"]))
            _create_table(f.create_group("grasps"), grasp_fields(dof, joints), dims)
            objects = f.create_group("objects")
            _create_table(objects, OBJECT_FIELDS, dims)
            objects.create_dataset("vertices", shape=(0, 3), maxshape=(None, 3), dtype="f4", chunks=(8192, 3),
                                   compression="gzip")
            objects.create_dataset("faces", shape=(0, 3), maxshape=(None, 3), dtype="i4", chunks=(8192, 3),
                                   compression="gzip")
            objects.create_dataset("face_labels", shape=(0,), maxshape=(None,), dtype="i1", chunks=(16384,),
                                   compression="gzip")
            progress = f.create_group("progress")
            for name in ("unit_id", "row_start", "row_stop", "object_start", "object_stop"):
                progress.create_dataset(name, shape=(0,), maxshape=(None,), dtype="i8", chunks=(1024,))
        os.replace(tmp, self.path)

    @classmethod
    def open(cls, path: str | Path) -> GraspStore:
        """An existing dataset, repaired from its journal if a previous run was killed mid-write."""
        store = cls(Path(path))
        if not store.path.exists() and not store.journal.exists():
            raise DatasetError(f"{store.path}: no such dataset; create it with `adfg-warp synth --out {store.path}`")
        store._recover()
        return store

    def _check_format(self, f: h5py.File) -> None:
        if f.attrs.get("format") != FORMAT_NAME:
            raise DatasetError(f"{self.path}: not an adfg-warp grasp dataset (attribute 'format' is "
                               f"{f.attrs.get('format')!r}, expected {FORMAT_NAME!r})")
        if int(f.attrs.get("format_version", -1)) > FORMAT_VERSION:
            raise DatasetError(f"{self.path}: format_version {f.attrs['format_version']} is newer than this "
                               f"adfg-warp ({FORMAT_VERSION}); upgrade adfg-warp")

    def _recover(self) -> None:
        readable = False
        if self.path.exists():
            try:
                with h5py.File(self.path, "r") as f:
                    self._check_format(f)
                    readable = "progress" in f and "grasps" in f
            except DatasetError:
                raise
            except (OSError, KeyError, RuntimeError):
                readable = False
        if not readable:
            header = self.journal / "header.npz"
            if not header.exists():
                raise DatasetError(f"{self.path}: unreadable HDF5 file and no journal in {self.journal} to rebuild "
                                   "it from; delete it and run again")
            attrs = json.loads(str(np.load(header)["attrs"]))
            self._init_file(attrs)
        with h5py.File(self.path, "a") as f:
            self._truncate_to_progress(f)
            done = set(int(u) for u in f["progress/unit_id"][:])
            for unit_id, part in self._journal_units():
                if unit_id not in done:
                    with np.load(part, allow_pickle=False) as data:
                        self._append_unit(f, unit_id, _unpack(data))
            f.flush()

    def _journal_units(self) -> list[tuple[int, Path]]:
        if not self.journal.exists():
            return []
        units = []
        for part in self.journal.iterdir():
            m = _UNIT_FILE.fullmatch(part.name)
            if m:  # half-written "unit_*.tmp.npz" files never match
                units.append((int(m.group(1)), part))
        return sorted(units)

    @staticmethod
    def _truncate_to_progress(f: h5py.File) -> None:
        prog = f["progress"]
        n_units = min(prog[k].shape[0] for k in prog)
        for k in prog:
            prog[k].resize(n_units, axis=0)
        rows = int(prog["row_stop"][n_units - 1]) if n_units else 0
        objs = int(prog["object_stop"][n_units - 1]) if n_units else 0
        for ds in f["grasps"].values():
            if ds.shape[0] != rows:
                ds.resize(rows, axis=0)
        obj = f["objects"]
        for name in OBJECT_FIELDS:
            if obj[name].shape[0] != objs:
                obj[name].resize(objs, axis=0)
        verts = int(obj["vertex_start"][objs - 1] + obj["vertex_count"][objs - 1]) if objs else 0
        faces = int(obj["face_start"][objs - 1] + obj["face_count"][objs - 1]) if objs else 0
        obj["vertices"].resize(verts, axis=0)
        obj["faces"].resize(faces, axis=0)
        obj["face_labels"].resize(faces, axis=0)

    # ----------------------------------------------------------------- writing
    def committed_units(self) -> set[int]:
        """Ids of the work units already in the dataset."""
        with h5py.File(self.path, "r") as f:
            return set(int(u) for u in f["progress/unit_id"][:])

    def commit_unit(self, unit_id: int, grasps: dict[str, np.ndarray], objects: list[dict] | None = None) -> None:
        """Journal, then append one finished work unit: its new objects (dicts of OBJECT_FIELDS + ``vertices``,
        ``faces``, ``face_labels``) and its grasp rows (a dict of ``/grasps`` fields; missing fields get fill
        values). Grasps name their object by ``grasps["object_name"]`` (str array) instead of ``object_index``;
        the row is resolved when the unit is appended, so a rebuild from the journal gives the same rows."""
        packed = _pack(grasps, objects or [])
        self.journal.mkdir(parents=True, exist_ok=True)
        tmp = self.journal / f"unit_{unit_id:08d}.tmp.npz"
        np.savez(tmp, **packed)
        os.replace(tmp, self.journal / f"unit_{unit_id:08d}.npz")
        with h5py.File(self.path, "a") as f:
            self._append_unit(f, unit_id, _unpack(packed))
            f.flush()

    @staticmethod
    def _append_unit(f: h5py.File, unit_id: int, unit: dict) -> None:
        grasps, objects = unit["grasps"], unit["objects"]
        obj = f["objects"]
        object_start = obj["name"].shape[0]
        known = {n.decode() for n in obj["name"][:]}
        objects = [o for o in objects if _text(o["name"]) not in known]  # an object is stored once
        for k, o in enumerate(objects):
            v_start, f_start = obj["vertices"].shape[0], obj["faces"].shape[0]
            _append(obj["vertices"], np.asarray(o["vertices"], np.float32))
            _append(obj["faces"], np.asarray(o["faces"], np.int32))
            _append(obj["face_labels"], np.asarray(o["face_labels"], np.int8))
            row = dict(o, name=_text(o["name"]), vertex_start=v_start, vertex_count=len(o["vertices"]), face_start=f_start,
                       face_count=len(o["faces"]))
            for name, field in OBJECT_FIELDS.items():
                _append(obj[name], np.asarray([row.get(name, field.fill)], dtype=obj[name].dtype))
        g = f["grasps"]
        grasps = dict(grasps)
        names = grasps.pop("object_name", None)
        if names is None:
            raise DatasetError(f"unit {unit_id}: grasps need an 'object_name' field")
        table = {_text(n): i for i, n in enumerate(obj["name"][:])}
        try:
            grasps["object_index"] = np.array([table[str(n)] for n in names], dtype=np.int32)
        except KeyError as exc:
            raise DatasetError(f"unit {unit_id}: grasp refers to object {exc.args[0]!r}, which is neither in the "
                               "dataset nor in this unit") from None
        count = len(names)
        row_start = g["q"].shape[0]
        for name, ds in g.items():
            if name in grasps:
                values = np.asarray(grasps[name])
            else:
                values = np.full((count, *ds.shape[1:]), ds.fillvalue, dtype=ds.dtype)
            if len(values) != count:
                raise DatasetError(f"unit {unit_id}: field {name} has {len(values)} rows, expected {count}")
            _append(ds, values.astype(ds.dtype, copy=False))
        unknown = set(grasps) - set(g)
        if unknown:
            raise DatasetError(f"unit {unit_id}: unknown grasp fields {sorted(unknown)}")
        p = f["progress"]
        for name, value in (("row_start", row_start), ("row_stop", row_start + count),
                            ("object_start", object_start), ("object_stop", object_start + len(objects)),
                            ("unit_id", unit_id)):
            _append(p[name], np.asarray([value], np.int64))

    def mark_complete(self) -> None:
        """Flag the dataset complete and delete the journal (the HDF5 file is the only copy from here on)."""
        with h5py.File(self.path, "a") as f:
            f.attrs["complete"] = True
            f.flush()
        if self.journal.exists():
            shutil.rmtree(self.journal)

    def update_grasps(self, rows: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Write ``values`` (dict of /grasps fields) into the given rows in place (used by ``validate``)."""
        rows = np.asarray(rows, dtype=np.int64)
        order = np.argsort(rows)
        with h5py.File(self.path, "a") as f:
            for name, v in values.items():
                ds = f["grasps"][name]
                ds[rows[order]] = np.asarray(v)[order].astype(ds.dtype, copy=False)
            f.flush()

    # ----------------------------------------------------------------- reading
    def attrs(self) -> dict[str, Any]:
        """Root attributes, JSON fields decoded."""
        with h5py.File(self.path, "r") as f:
            out = dict(f.attrs)
        for key in ("joint_names", "dof_names", "functional_fingers", "loss_terms", "reject_reasons", "config"):
            if key in out:
                out[key] = json.loads(out[key])
        return out

    def grasp_count(self) -> int:
        with h5py.File(self.path, "r") as f:
            return int(f["grasps/q"].shape[0])

    def read_grasps(self, fields: Iterable[str] | None = None, rows: slice | np.ndarray | None = None) -> dict:
        """Dict of /grasps fields (all when ``fields`` is None), restricted to ``rows``."""
        with h5py.File(self.path, "r") as f:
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
        """Dict of /objects per-object fields (strings decoded)."""
        with h5py.File(self.path, "r") as f:
            out = {n: f["objects"][n][:] for n in OBJECT_FIELDS}
        for n in ("name", "category", "source", "file_hash"):
            out[n] = np.array([s.decode() for s in out[n]], dtype=object)
        return out

    def object_mesh(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(vertices [V,3] m, faces [F,3], face_labels [F]) of object ``index`` as stored (canonical frame)."""
        with h5py.File(self.path, "r") as f:
            o = f["objects"]
            if not 0 <= index < o["name"].shape[0]:
                raise DatasetError(f"{self.path}: no object {index} (dataset has {o['name'].shape[0]})")
            vs, vc = int(o["vertex_start"][index]), int(o["vertex_count"][index])
            fs, fc = int(o["face_start"][index]), int(o["face_count"][index])
            return o["vertices"][vs:vs + vc], o["faces"][fs:fs + fc], o["face_labels"][fs:fs + fc]


class _DictArchive(dict):
    """A packed dict seen through the NpzFile interface (``files`` + item access)."""

    @property
    def files(self) -> list[str]:
        return list(self)


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray):
        return _text(value.item())
    return str(value)


def _pack(grasps: dict[str, np.ndarray], objects: list[dict]) -> dict[str, np.ndarray]:
    packed = {f"g__{k}": np.asarray(v) if k != "object_name" else np.asarray([str(n).encode() for n in v])
              for k, v in grasps.items()}
    packed["object_count"] = np.asarray(len(objects))
    for i, o in enumerate(objects):
        for k, v in o.items():
            arr = np.asarray(v)
            if arr.dtype.kind in "US":
                arr = np.asarray(str(v).encode())
            packed[f"o{i}__{k}"] = arr
    return packed


def _unpack(data) -> dict:
    if isinstance(data, dict):
        data = _DictArchive(data)
    grasps = {k[3:]: data[k] for k in data.files if k.startswith("g__")}
    if "object_name" in grasps:
        grasps["object_name"] = [n.decode() if isinstance(n, bytes) else str(n) for n in grasps["object_name"]]
    count = int(data["object_count"])
    objects = []
    for i in range(count):
        prefix = f"o{i}__"
        o = {}
        for k in data.files:
            if k.startswith(prefix):
                v = data[k]
                o[k[len(prefix):]] = v.item() if v.dtype.kind == "S" else v
        objects.append(o)
    return {"grasps": grasps, "objects": objects}
