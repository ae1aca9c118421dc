"""Asset directories: one binary PLY mesh + one ``.npz`` of labels and metadata per asset, and a JSON index.

Layout of a directory written by :func:`save_assets` (documented in docs/objects.md)::

    DIR/assets.json          {"format": "adfg-warp-assets", "version": 1, "assets": [{"name", "category",
                              "mesh", "labels", "face_count", "extent", "source", "seed", "raw_to_canonical"},
                              ...]}   (raw_to_canonical: 4×4 nested list, ObjectAsset.raw_to_canonical)
    DIR/<name>.ply           binary little-endian PLY, float64 vertices [m], int32 faces in asset order
    DIR/<name>.npz           face_labels int8 [F] (absent when unlabelled), vertices_sha / faces_sha (content
                             checks), meta_json (JSON of name, category, source, seed, meta)

:func:`load_asset_dir` reads the index when present, else every ``*.ply`` with a sibling ``.npz``; a PLY without
its ``.npz`` is loaded as an unlabelled asset of the category given by the caller.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

import numpy as np
import trimesh

from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.objects.categories import CATEGORIES

FORMAT_NAME = "adfg-warp-assets"
FORMAT_VERSION = 1
INDEX_FILE = "assets.json"


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:16]


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"meta value of type {type(value).__name__} is not JSON-serialisable")


def write_ply(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Binary little-endian PLY with float64 vertices and int32 triangle indices (trimesh's writer uses float32)."""
    header = (f"ply\nformat binary_little_endian 1.0\ncomment adfg-warp asset [m]\nelement vertex {len(vertices)}\n"
              "property double x\nproperty double y\nproperty double z\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    records = np.empty(len(faces), dtype=[("count", "u1"), ("index", "<i4", (3,))])
    records["count"] = 3
    records["index"] = faces
    with open(path, "wb") as stream:
        stream.write(header.encode("ascii"))
        stream.write(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
        stream.write(records.tobytes())


def save_asset(asset: ObjectAsset, directory: str | Path) -> dict:
    """Write ``asset`` as ``<name>.ply`` + ``<name>.npz`` into ``directory``; returns its index entry."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    vertices = np.asarray(asset.vertices, dtype=np.float64)
    faces = np.asarray(asset.faces, dtype=np.int64)
    mesh_path = directory / f"{asset.name}.ply"
    write_ply(mesh_path, vertices, faces)
    header = {"name": asset.name, "category": asset.category, "source": asset.source, "seed": asset.seed,
              "meta": asset.meta}
    arrays = {"meta_json": np.array(json.dumps(header, default=_json_default, sort_keys=True)),
              "vertices_sha": np.array(_digest(vertices)), "faces_sha": np.array(_digest(faces))}
    if asset.face_labels is not None:
        if len(asset.face_labels) != len(faces):
            raise AssetError(f"{asset.name}: face_labels has {len(asset.face_labels)} entries for {len(faces)} faces")
        arrays["face_labels"] = np.asarray(asset.face_labels, dtype=np.int8)
    np.savez_compressed(directory / f"{asset.name}.npz", **arrays)
    return {"name": asset.name, "category": asset.category, "mesh": mesh_path.name, "labels": f"{asset.name}.npz",
            "face_count": int(len(faces)), "extent": asset.extent, "source": asset.source, "seed": asset.seed,
            "raw_to_canonical": asset.raw_to_canonical.tolist()}


def save_assets(assets: list[ObjectAsset], directory: str | Path) -> Path:
    """Write every asset and (re)write the directory index, merging with entries already there; returns the index
    path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    index_path = directory / INDEX_FILE
    entries: dict[str, dict] = {}
    if index_path.is_file():
        for entry in _read_index(index_path):
            entries[entry["name"]] = entry
    for asset in assets:
        entries[asset.name] = save_asset(asset, directory)
    index = {"format": FORMAT_NAME, "version": FORMAT_VERSION,
             "assets": sorted(entries.values(), key=lambda e: e["name"])}
    index_path.write_text(json.dumps(index, indent=1, sort_keys=True, default=_json_default))
    return index_path


def _read_index(index_path: Path) -> list[dict]:
    try:
        index = json.loads(index_path.read_text())
    except json.JSONDecodeError as exc:
        raise AssetError(f"{index_path}: not valid JSON ({exc.msg} at line {exc.lineno}); delete it to rescan the "
                         "directory") from None
    if not isinstance(index, dict) or index.get("format") != FORMAT_NAME:
        raise AssetError(f"{index_path}: not an adfg-warp asset index (field 'format' must be {FORMAT_NAME!r})")
    if index.get("version") != FORMAT_VERSION:
        raise AssetError(f"{index_path}: format version {index.get('version')!r}, this adfg-warp reads "
                         f"{FORMAT_VERSION}")
    return list(index.get("assets", []))


def load_asset(mesh_path: str | Path, *, category: str | None = None) -> ObjectAsset:
    """Read one stored asset from its ``.ply`` (and sibling ``.npz`` when present)."""
    mesh_path = Path(mesh_path)
    if not mesh_path.is_file():
        raise AssetError(f"{mesh_path}: mesh file not found")
    try:
        mesh = trimesh.load(str(mesh_path), force="mesh", process=False)
    except Exception as exc:
        raise AssetError(f"{mesh_path}: unreadable PLY ({type(exc).__name__}); re-run the command that "
                         "wrote it") from None
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    labels_path = mesh_path.with_suffix(".npz")
    if not labels_path.is_file():
        if category not in CATEGORIES:
            raise AssetError(f"{mesh_path}: no {labels_path.name} beside it; pass the category of this unlabelled mesh")
        return ObjectAsset(name=mesh_path.stem, category=category, vertices=vertices, faces=faces, face_labels=None,
                           source=str(mesh_path))
    with np.load(labels_path, allow_pickle=False) as data:
        header = json.loads(str(data["meta_json"]))
        labels = data["face_labels"].astype(np.int8) if "face_labels" in data.files else None
        if str(data["faces_sha"]) != _digest(faces) or str(data["vertices_sha"]) != _digest(vertices):
            raise AssetError(f"{mesh_path}: mesh does not match {labels_path.name} (edited or mixed up); "
                             "regenerate both")
    if labels is not None and len(labels) != len(faces):
        raise AssetError(f"{labels_path}: {len(labels)} labels for {len(faces)} faces")
    return ObjectAsset(name=header["name"], category=header["category"], vertices=vertices, faces=faces,
                       face_labels=labels, source=header.get("source", str(mesh_path)), seed=header.get("seed"),
                       meta=header.get("meta", {}))


def list_asset_files(directory: str | Path) -> list[Path]:
    """Mesh files (``.ply``) of the assets stored in ``directory``, sorted by name; empty when there are none."""
    directory = Path(directory)
    if not directory.is_dir():
        raise AssetError(f"{directory}: asset directory not found")
    index_path = directory / INDEX_FILE
    if index_path.is_file():
        return sorted((directory / entry["mesh"] for entry in _read_index(index_path)), key=lambda p: p.stem)
    return sorted(directory.glob("*.ply"), key=lambda p: p.stem)


@functools.lru_cache(maxsize=8)
def _index_categories(index_path: Path, mtime_ns: int) -> dict[str, str]:
    """Mesh file name → category of an index (cached per file version: ``mtime_ns`` is part of the key)."""
    return {e["mesh"]: str(e["category"]) for e in _read_index(index_path) if e.get("mesh") and e.get("category")}


def stored_category(mesh_path: str | Path) -> str | None:
    """The category recorded for a stored asset's ``.ply``: its ``assets.json`` entry, else its ``.npz`` header;
    ``None`` for a bare PLY."""
    mesh_path = Path(mesh_path)
    index_path = mesh_path.parent / INDEX_FILE
    if index_path.is_file():
        category = _index_categories(index_path, index_path.stat().st_mtime_ns).get(mesh_path.name)
        if category:
            return category
    labels_path = mesh_path.with_suffix(".npz")
    if labels_path.is_file():
        with np.load(labels_path, allow_pickle=False) as data:
            return str(json.loads(str(data["meta_json"]))["category"])
    return None


def load_asset_dir(directory: str | Path, *, category: str | None = None) -> list[ObjectAsset]:
    """Every asset stored in ``directory``, sorted by name; ``category`` only for PLYs without a ``.npz``."""
    paths = list_asset_files(directory)
    if not paths:
        raise AssetError(f"{directory}: no assets (no {INDEX_FILE} and no .ply files); run `adfg-warp assets generate`")
    return sorted((load_asset(p, category=category) for p in paths), key=lambda a: a.name)
