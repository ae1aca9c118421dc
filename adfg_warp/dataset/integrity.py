"""Checksummed work units: the rows a unit adds, the check of a file against its checksums and its journal, and the
rebuild of a file from its intact units and its journal.

Every committed unit has a row in ``/progress``: its row ranges in ``/grasps``, ``/objects`` and the mesh arrays
(``bounds``), how many grasps it synthesized (``synthesized``) and one 64-bit BLAKE2b digest per column of the rows it
wrote (``digest``, column names in its ``columns`` attribute). A digest is taken of the bytes handed to HDF5, before
the write, so a later read that differs is damage.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

import h5py
import numpy as np

from adfg_warp.dataset.journal import as_text
from adfg_warp.dataset.schema import MESH_FIELDS, OBJECT_FIELDS, REJECT_REASONS, Field, tail_shape
from adfg_warp.errors import DatasetError

BOUNDS = ("row_start", "row_stop", "object_start", "object_stop", "vertex_start", "vertex_stop", "face_start",
          "face_stop")
"""Columns of ``/progress/bounds``; each pair is a half-open row range."""

SYNTH_COUNTS = ("synthesized", "accepted", *(f"failed_{r}" for r in REJECT_REASONS))
"""Columns of ``/progress/synthesized`` (all −1 when the writer did not say)."""

_STOP_OF = {"grasps": 1, "objects": 3, "vertices": 5, "faces": 7, "face_labels": 7}


def file_sha256(path) -> str:
    """sha256 of a file's bytes (hex), read in 1 MiB blocks (provenance of derived datasets and run logs)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def digest(values: np.ndarray) -> np.uint64:
    """64-bit BLAKE2b of an array's dtype, shape and bytes."""
    a = np.ascontiguousarray(values)
    h = hashlib.blake2b(digest_size=8)
    h.update(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return np.uint64(int.from_bytes(h.digest(), "little"))


def columns(grasp_names) -> list[str]:
    """Digest columns, in order: every /grasps field, every /objects field, the mesh arrays."""
    return ([f"grasps/{n}" for n in sorted(grasp_names)] + [f"objects/{n}" for n in sorted(OBJECT_FIELDS)]
            + [f"objects/{n}" for n in MESH_FIELDS])


def synth_counts(reject_mask: np.ndarray | None) -> np.ndarray:
    """``SYNTH_COUNTS`` of one unit from the reject masks of every grasp it synthesized (stored or not)."""
    if reject_mask is None:
        return np.full(len(SYNTH_COUNTS), -1, np.int64)
    m = np.asarray(reject_mask).astype(np.int64)
    return np.array([len(m), int(np.count_nonzero(m == 0)),
                     *(int(np.count_nonzero(m & (1 << b))) for b in range(len(REJECT_REASONS)))], np.int64)


@dataclass
class State:
    """Where the next unit's rows go: object name -> row, and the row counts of each table."""

    names: dict[str, int] = field(default_factory=dict)
    stops: np.ndarray = field(default_factory=lambda: np.zeros(4, np.int64))  # grasps, objects, vertices, faces


@dataclass
class UnitRows:
    """Everything one unit adds to a file, in stored dtypes."""

    unit_id: int
    grasps: dict[str, np.ndarray]
    objects: dict[str, np.ndarray]
    mesh: dict[str, np.ndarray]
    bounds: np.ndarray
    synthesized: np.ndarray

    def digests(self, cols: list[str]) -> np.ndarray:
        return np.array([digest(self.column(c)) for c in cols], np.uint64)

    def column(self, col: str) -> np.ndarray:
        group, name = col.split("/", 1)
        if group == "grasps":
            return self.grasps[name]
        return self.mesh[name] if name in MESH_FIELDS else self.objects[name]


def layout(unit_id: int, unit: dict, gfields: dict[str, Field], dims: dict, state: State) -> UnitRows:
    """The rows of a unit appended after ``state`` (which it advances); bad input raises before anything is written.

    Grasps name their object by ``object_name``; an object already in the file (or earlier in the unit) is stored once.
    """
    grasps = dict(unit["grasps"])
    names = grasps.pop("object_name", None)
    if names is None:
        raise DatasetError(f"unit {unit_id}: grasps need an 'object_name' field")
    unknown = set(grasps) - set(gfields)
    if unknown:
        raise DatasetError(f"unit {unit_id}: unknown grasp fields {sorted(unknown)}")
    table = dict(state.names)
    g0, o0, v0, f0 = (int(x) for x in state.stops)
    rows = {n: [] for n in OBJECT_FIELDS}
    mesh = {n: [] for n in MESH_FIELDS}
    v, fc = v0, f0
    for o in unit["objects"]:
        name = as_text(o["name"])
        if name in table:
            continue
        table[name] = o0 + len(rows["name"])
        verts, faces = np.asarray(o["vertices"], np.float32), np.asarray(o["faces"], np.int32)
        mesh["vertices"].append(verts)
        mesh["faces"].append(faces)
        mesh["face_labels"].append(np.asarray(o["face_labels"], np.int8))
        row = dict(o, name=name, vertex_start=v, vertex_count=len(verts), face_start=fc, face_count=len(faces))
        v, fc = v + len(verts), fc + len(faces)
        for fname, f in OBJECT_FIELDS.items():
            value = np.asarray([row.get(fname, f.fill)], dtype=f.dtype)
            if value.shape[1:] != tail_shape(f, dims):
                raise DatasetError(f"unit {unit_id}: object {name!r} field {fname} has shape {value.shape[1:]}, "
                                   f"expected {tail_shape(f, dims)}")
            rows[fname].append(value)
    objects = {n: (np.concatenate(r) if r else np.zeros((0, *tail_shape(OBJECT_FIELDS[n], dims)),
                                                        OBJECT_FIELDS[n].dtype)) for n, r in rows.items()}
    mesh = {n: (np.concatenate(m) if m else np.zeros((0,) if w is None else (0, w), dt))
            for (n, m), (dt, w) in zip(mesh.items(), MESH_FIELDS.values())}
    try:
        grasps["object_index"] = np.array([table[str(n)] for n in names], dtype=np.int32)
    except KeyError as exc:
        raise DatasetError(f"unit {unit_id}: grasp refers to object {exc.args[0]!r}, which is neither in the "
                           "dataset nor in this unit") from None
    count = len(names)
    out = {}
    for name, f in gfields.items():
        tail = tail_shape(f, dims)
        values = np.asarray(grasps[name]) if name in grasps else np.full((count, *tail), f.fill, dtype=f.dtype)
        if len(values) != count:
            raise DatasetError(f"unit {unit_id}: field {name} has {len(values)} rows, expected {count}")
        values = values.astype(f.dtype, copy=False)
        if values.shape[1:] != tail:
            raise DatasetError(f"unit {unit_id}: field {name} has rows of shape {values.shape[1:]}, expected {tail}")
        out[name] = values
    bounds = np.array([g0, g0 + count, o0, o0 + len(objects["name"]), v0, v, f0, fc], np.int64)
    counts = unit.get("synthesized")
    synthesized = np.full(len(SYNTH_COUNTS), -1, np.int64) if counts is None else np.asarray(counts, np.int64)
    state.names = table
    state.stops = bounds[[1, 3, 5, 7]].copy()
    return UnitRows(unit_id, out, objects, mesh, bounds, synthesized)


def _append(ds: h5py.Dataset, values: np.ndarray) -> None:
    start = ds.shape[0]
    ds.resize(start + len(values), axis=0)
    ds[start:] = values


def write_unit(f: h5py.File, rows: UnitRows) -> None:
    """Append a unit's rows, then its ``/progress`` row (the commit record) last."""
    obj = f["objects"]
    for name, values in rows.mesh.items():
        _append(obj[name], values)
    for name, values in rows.objects.items():
        _append(obj[name], values)
    for name, values in rows.grasps.items():
        _append(f["grasps"][name], values)
    p = f["progress"]
    cols = json.loads(p["digest"].attrs["columns"])
    _append(p["digest"], rows.digests(cols)[None])
    _append(p["bounds"], rows.bounds[None])
    _append(p["synthesized"], rows.synthesized[None])
    _append(p["unit_id"], np.asarray([rows.unit_id], np.int64))  # last: a unit counts once this row exists


def create_progress(f: h5py.File, grasp_names) -> None:
    """The ``/progress`` group of a new file."""
    p = f.create_group("progress")
    p.create_dataset("unit_id", shape=(0,), maxshape=(None,), dtype="i8", chunks=(1024,))
    p.create_dataset("bounds", shape=(0, len(BOUNDS)), maxshape=(None, len(BOUNDS)), dtype="i8",
                     chunks=(1024, len(BOUNDS)))
    p["bounds"].attrs["columns"] = json.dumps(list(BOUNDS))
    cols = columns(grasp_names)
    p.create_dataset("digest", shape=(0, len(cols)), maxshape=(None, len(cols)), dtype="u8", chunks=(64, len(cols)))
    p["digest"].attrs["columns"] = json.dumps(cols)
    p.create_dataset("synthesized", shape=(0, len(SYNTH_COUNTS)), maxshape=(None, len(SYNTH_COUNTS)), dtype="i8",
                     chunks=(1024, len(SYNTH_COUNTS)))
    p["synthesized"].attrs["columns"] = json.dumps(list(SYNTH_COUNTS))


def read_unit(f: h5py.File, unit_id: int, bounds: np.ndarray, synthesized: np.ndarray) -> UnitRows:
    """A committed unit's rows as stored."""
    g0, g1, o0, o1, v0, v1, f0, f1 = (int(b) for b in bounds)
    obj = f["objects"]
    mesh = {n: obj[n][v0:v1] if n == "vertices" else obj[n][f0:f1] for n in MESH_FIELDS}
    return UnitRows(unit_id, {n: ds[g0:g1] for n, ds in f["grasps"].items()},
                    {n: obj[n][o0:o1] for n in OBJECT_FIELDS if n in obj}, mesh, np.asarray(bounds, np.int64),
                    np.asarray(synthesized, np.int64))


def column_range(col: str, bounds: np.ndarray) -> tuple[int, int]:
    """The half-open row range of ``col`` that a unit with ``bounds`` owns."""
    group, name = col.split("/", 1)
    stop = _STOP_OF["grasps"] if group == "grasps" else _STOP_OF.get(name, _STOP_OF["objects"])
    return int(bounds[stop - 1]), int(bounds[stop])


def progress_arrays(f: h5py.File) -> dict[str, np.ndarray]:
    """The consistent prefix of ``/progress`` (an interrupted commit leaves some columns one row longer)."""
    p = f["progress"]
    if "bounds" not in p:  # a file from before checksums: derive what can be derived
        n = min(p[k].shape[0] for k in p)
        rs, re_, os_, oe = (p[k][:n] for k in ("row_start", "row_stop", "object_start", "object_stop"))
        obj = f["objects"]
        vs, vc = obj["vertex_start"][:], obj["vertex_count"][:]
        fs, fc = obj["face_start"][:], obj["face_count"][:]
        vstop = np.array([int(vs[o - 1] + vc[o - 1]) if o else 0 for o in oe], np.int64)
        fstop = np.array([int(fs[o - 1] + fc[o - 1]) if o else 0 for o in oe], np.int64)
        vstart, fstart = np.concatenate([[0], vstop[:-1]]), np.concatenate([[0], fstop[:-1]])
        bounds = np.stack([rs, re_, os_, oe, vstart[:n], vstop, fstart[:n], fstop], 1).astype(np.int64)
        return {"unit_id": p["unit_id"][:n], "bounds": bounds.reshape(n, len(BOUNDS)), "digest": None,
                "synthesized": np.full((n, len(SYNTH_COUNTS)), -1, np.int64), "columns": None, "ragged": 0}
    lengths = [p[k].shape[0] for k in ("digest", "bounds", "synthesized", "unit_id")]
    n = min(lengths)  # unit_id is written last: a unit without it was never committed
    return {"unit_id": p["unit_id"][:n], "bounds": p["bounds"][:n], "digest": p["digest"][:n],
            "synthesized": p["synthesized"][:n], "columns": json.loads(p["digest"].attrs["columns"]),
            "ragged": max(lengths) - n}
