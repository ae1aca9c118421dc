"""Mesh ingestion: OBJ/PLY/STL/OFF/GLB/GLTF files → cleaned, filtered, unit-converted assets in the canonical frame.

Pipeline of :func:`ingest_mesh` (every rejection raises :class:`AssetError` naming the file and the reason):

1. file checks: exists, known extension, not 0 bytes, size within ``filters.file_size_mb`` when that window is set
   (MB = 10⁶ bytes; off by default);
2. load with trimesh (scenes are flattened with their node transforms); unreadable files are rejected;
3. geometry checks: at least one triangle, every vertex finite (NaN/Inf are rejected: a file that carries them was
   exported wrongly and should be fixed at the source, not silently patched);
4. cleaning: duplicate vertices merged, degenerate (zero-area) and duplicate faces dropped, unreferenced vertices
   removed; then ``keep="all"`` (the default) keeps every connected component, ``keep="largest"`` only the one
   with the largest area, with an :class:`IngestWarning` naming the dropped area;
5. filters: face count within ``filters.face_count``, not flat (smallest / largest OBB extent ≥
   ``filters.min_thickness_ratio``), optionally watertight (closed, consistently wound, no overlapping components);
6. unit: ``"m"``, ``"cm"``, ``"mm"``, ``"in"`` as given; ``"auto"`` picks the one of m / cm / mm that puts the OBB's
   largest extent within [S_low / 2, 2 · S_high] of the category, and refuses when none does; ``"normalized"``
   (for generator output of arbitrary scale) sets the extent to the geometric mean of S_low and S_high;
7. orientation: winding made consistent where it was not, and a closed mesh with negative volume is inverted;
8. canonical frame (:mod:`adfg_warp.objects.frame`).

``meta`` records the file hash, unit and factor, every count of removed items, the component choice, the mesh report
(:func:`~adfg_warp.objects.frame.mesh_report`: closed, winding, components and their overlap) and
``raw_to_canonical``: the 4×4 matrix that maps a point of the file (file units) onto the asset (canonical frame,
metres), ``x_asset = A[:3, :3] @ x_file + A[:3, 3]`` (:attr:`ObjectAsset.raw_to_canonical`). Ingested assets carry
``face_labels=None``: the affordance stage labels them.
"""

from __future__ import annotations

import hashlib
import re
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import trimesh

from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.objects.categories import load_category
from adfg_warp.objects.frame import apply_transform, canonical_transform, face_areas_normals, mesh_report

MESH_SUFFIXES: tuple[str, ...] = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
"""File extensions ingestion reads."""

UNIT_FACTORS: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}
"""Metres per file unit."""

_AUTO_UNITS = ("m", "cm", "mm")


@dataclass(frozen=True)
class IngestFilters:
    """Acceptance windows of ingestion; ``None`` disables a window."""

    file_size_mb: tuple[float, float] | None = None
    """File size window [MB]; off by default (ScaleADFG kept generated meshes of 1-10 MB: ``(1.0, 10.0)``)."""
    face_count: tuple[int, int] | None = (4, 2_000_000)
    """Face count window after cleaning and component selection."""
    min_thickness_ratio: float = 1e-3
    """Smallest / largest OBB extent below which a mesh is rejected as flat."""
    require_watertight: bool = False
    """Reject meshes that are not watertight (open or non-manifold edges, inconsistent winding, overlapping
    components); off by default: later stages use winding numbers."""

    @classmethod
    def for_category(cls, category: str, **overrides) -> IngestFilters:
        """The category config's defaults (``ingest`` section), with keyword overrides."""
        spec = load_category(category)
        base = cls(file_size_mb=spec.ingest_file_size_mb, face_count=spec.ingest_face_count)
        return replace(base, **overrides)


class IngestWarning(UserWarning):
    """Ingestion changed what it was given beyond cleaning (e.g. dropped components); the message says how much."""


@dataclass(frozen=True)
class Rejection:
    """A file ingestion refused, and why."""

    path: str
    reason: str


def _name_for(path: Path, category: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", path.stem).strip("_") or "mesh"
    return f"{category}_{stem}"


def _load(path: Path) -> tuple[np.ndarray, np.ndarray]:
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for malformed files
        detail = str(exc).splitlines()[0] if str(exc) else ""
        raise AssetError(f"{path.name}: not a readable {path.suffix.lower()[1:].upper()} mesh "
                         f"({type(exc).__name__}: {detail[:160]})") from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise AssetError(f"{path.name}: holds no triangle mesh (got {type(loaded).__name__}); "
                         "export surfaces, not points")
    vertices = np.asarray(loaded.vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(loaded.faces, dtype=np.int64).reshape(-1, 3)
    return vertices, faces


def _clean(vertices: np.ndarray, faces: np.ndarray, meta: dict) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    before_v = len(mesh.vertices)
    mesh.merge_vertices()
    meta["merged_vertex_count"] = int(before_v - len(mesh.vertices))
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    extent = float(np.max(np.ptp(vertices, axis=0))) if len(vertices) else 0.0
    areas, _, _ = face_areas_normals(vertices, faces)
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    degenerate = repeated | (areas <= (1e-9 * extent) ** 2)
    meta["degenerate_face_count"] = int(np.sum(degenerate))
    faces = faces[~degenerate]
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    meta["duplicate_face_count"] = int(len(faces) - len(first))
    faces = faces[np.sort(first)]
    used = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    meta["unreferenced_vertex_count"] = int(len(vertices) - len(used))
    return vertices[used], remap[faces]


def _select_components(vertices: np.ndarray, faces: np.ndarray, keep: str, meta: dict) -> np.ndarray:
    mesh = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    labels = trimesh.graph.connected_component_labels(mesh.face_adjacency, node_count=len(faces))
    areas, _, _ = face_areas_normals(vertices, faces)
    comp_area = np.bincount(labels, weights=areas)
    meta["component_count"] = int(len(comp_area))
    if keep == "all" or len(comp_area) == 1:
        meta["dropped_component_count"] = 0
        meta["dropped_area_fraction"] = 0.0
        return faces
    largest = int(np.argmax(comp_area))
    meta["dropped_component_count"] = int(len(comp_area) - 1)
    meta["dropped_area_fraction"] = float(1.0 - comp_area[largest] / comp_area.sum())
    return faces[labels == largest]


def _warn_dropped(path: Path, meta: dict) -> None:
    if meta["dropped_component_count"]:
        warnings.warn(f"{path.name}: keep=largest dropped {meta['dropped_component_count']} of "
                      f"{meta['component_count']} connected components, "
                      f"{100.0 * meta['dropped_area_fraction']:.1f} % of the surface area "
                      "(keep=all, the default, keeps them)", IngestWarning, stacklevel=3)


def _unit_factor(path: Path, category: str, unit: str, extent: float, meta: dict) -> float:
    spec = load_category(category)
    if unit == "auto":
        low, high = spec.scale_low / 2.0, spec.scale_high * 2.0
        fits = [u for u in _AUTO_UNITS if low <= extent * UNIT_FACTORS[u] <= high]
        if len(fits) != 1:
            sizes = ", ".join(f"{extent * UNIT_FACTORS[u]:.4g} m as {u}" for u in _AUTO_UNITS)
            raise AssetError(
                f"{path.name}: cannot infer the unit: largest extent {extent:.4g} file units is {sizes}; "
                f"{'none' if not fits else ' and '.join(fits)} within [{low:.3g}, {high:.3g}] m plausible for a "
                f"{category}; pass unit='m'|'cm'|'mm'|'in', or unit='normalized' for meshes of arbitrary scale")
        meta["unit_detected"] = True
        unit = fits[0]
    elif unit == "normalized":
        meta["unit"] = "normalized"
        meta["unit_detected"] = False
        return float(np.sqrt(spec.scale_low * spec.scale_high) / extent)
    elif unit in UNIT_FACTORS:
        meta["unit_detected"] = False
    else:
        raise AssetError(f"{path.name}: unit {unit!r} is unknown; use auto, normalized, or one of "
                         f"{', '.join(UNIT_FACTORS)}")
    meta["unit"] = unit
    return UNIT_FACTORS[unit]


def ingest_mesh(path: str | Path, category: str, *, unit: str = "auto", keep: str = "all",
                filters: IngestFilters | None = None, name: str | None = None) -> ObjectAsset:
    """One mesh file → an unlabelled :class:`ObjectAsset` in metres and the canonical frame (see module docstring).

    ``filters`` defaults to :meth:`IngestFilters.for_category`; ``name`` defaults to ``<category>_<file stem>``.
    Raises :class:`AssetError` with the file name and the reason for every rejection.
    """
    path = Path(path)
    load_category(category)
    filters = IngestFilters.for_category(category) if filters is None else filters
    if keep not in ("largest", "all"):
        raise AssetError(f"{path.name}: keep={keep!r} is unknown; use 'all' or 'largest'")
    if not path.is_file():
        raise AssetError(f"{path}: file not found")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise AssetError(f"{path.name}: unsupported file type {path.suffix!r}; use one of {', '.join(MESH_SUFFIXES)}")
    size = path.stat().st_size
    if size == 0:
        raise AssetError(f"{path.name}: empty file (0 bytes)")
    if filters.file_size_mb is not None:
        low, high = filters.file_size_mb
        if not low <= size / 1e6 <= high:
            raise AssetError(f"{path.name}: file size {size / 1e6:.3g} MB outside the filter window "
                             f"[{low:g}, {high:g}] MB (filters.file_size_mb; widen it or pass None to disable)")
    meta: dict = {"file_bytes": int(size), "file_hash": hashlib.sha256(path.read_bytes()).hexdigest()}  # sha256
    vertices, faces = _load(path)
    if len(faces) == 0 or len(vertices) == 0:
        raise AssetError(f"{path.name}: contains no triangle faces")
    finite = np.isfinite(vertices).all(axis=1)
    if not finite.all():
        raise AssetError(f"{path.name}: {int(np.sum(~finite))} of {len(vertices)} vertices have NaN/Inf coordinates; "
                         f"re-export the mesh")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise AssetError(f"{path.name}: face indices out of range [0, {len(vertices)})")
    meta["raw_face_count"] = int(len(faces))
    vertices, faces = _clean(vertices, faces, meta)
    if len(faces) == 0:
        raise AssetError(f"{path.name}: every face is degenerate (zero area)")
    faces = _select_components(vertices, faces, keep, meta)
    _warn_dropped(path, meta)
    used = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    vertices, faces = vertices[used], remap[faces]
    if filters.face_count is not None and not filters.face_count[0] <= len(faces) <= filters.face_count[1]:
        raise AssetError(f"{path.name}: {len(faces)} faces after cleaning, outside the filter window "
                         f"{list(filters.face_count)} (filters.face_count)")
    try:
        to_canonical = canonical_transform(vertices, faces)
    except Exception as exc:  # qhull fails on coplanar / collinear input
        raise AssetError(f"{path.name}: degenerate geometry, no oriented bounding box ({type(exc).__name__})") from None
    local = apply_transform(vertices, to_canonical)
    box = np.ptp(local, axis=0)
    if box.max() <= 0.0 or box.min() / box.max() < filters.min_thickness_ratio:
        raise AssetError(f"{path.name}: flat geometry (OBB extents {np.round(box, 6).tolist()} file units; "
                         f"thickness ratio below filters.min_thickness_ratio={filters.min_thickness_ratio:g})")
    meta["raw_extent"] = float(box.max())
    factor = _unit_factor(path, category, unit, float(box.max()), meta)
    meta["unit_factor"] = factor
    vertices = local * factor
    raw_to_canonical = to_canonical.copy()
    raw_to_canonical[:3, :] *= factor  # x_asset = factor · (R x_file + t): cleaning only drops or merges vertices
    meta["raw_to_canonical"] = raw_to_canonical.tolist()
    report = mesh_report(vertices, faces)
    meta["winding_fixed"] = False
    meta["inverted_fixed"] = False
    if not report["winding_consistent"]:
        mesh = trimesh.Trimesh(vertices, faces, process=False, validate=False)
        trimesh.repair.fix_winding(mesh)
        faces = np.asarray(mesh.faces, dtype=np.int64)
        meta["winding_fixed"] = True
        report = mesh_report(vertices, faces)
    if report["closed"] and report["winding_consistent"] and report["volume"] < 0:
        faces = faces[:, ::-1].copy()
        meta["inverted_fixed"] = True
        report = mesh_report(vertices, faces)
    if filters.require_watertight and not report["watertight"]:
        raise AssetError(f"{path.name}: not watertight ({report['boundary_edge_count']} boundary, "
                         f"{report['nonmanifold_edge_count']} non-manifold edges, winding "
                         f"{'consistent' if report['winding_consistent'] else 'inconsistent'}, overlapping "
                         f"components: {report['components_overlap']}; filters.require_watertight)")
    meta["mesh"] = report
    meta["keep"] = keep
    return ObjectAsset(name=name or _name_for(path, category), category=category, vertices=vertices, faces=faces,
                       face_labels=None, source=str(path), seed=None, meta=meta)


def expand_paths(paths: list[str | Path]) -> list[Path]:
    """Files named in ``paths``, with directories replaced by their mesh files (recursive, sorted)."""
    out: list[Path] = []
    for entry in map(Path, paths):
        if entry.is_dir():
            out.extend(sorted(p for p in entry.rglob("*") if p.is_file() and p.suffix.lower() in MESH_SUFFIXES))
        else:
            out.append(entry)
    return out


def ingest_paths(paths: list[str | Path], category: str, *, unit: str = "auto", keep: str = "all",
                 filters: IngestFilters | None = None) -> tuple[list[ObjectAsset], list[Rejection]]:
    """Ingest many files (directories expand to their mesh files); every file ends up accepted or rejected.

    Returns the accepted assets (unique names: repeats get ``_2``, ``_3``, ...) and one :class:`Rejection` per
    refused file, in input order.
    """
    assets: list[ObjectAsset] = []
    rejected: list[Rejection] = []
    names: set[str] = set()
    for path in expand_paths(paths):
        try:
            asset = ingest_mesh(path, category, unit=unit, keep=keep, filters=filters)
        except AssetError as exc:
            rejected.append(Rejection(str(path), str(exc)))
            continue
        name, k = asset.name, 1
        while name in names:
            k += 1
            name = f"{asset.name}_{k}"
        names.add(name)
        if name != asset.name:
            asset = replace(asset, name=name)
        assets.append(asset)
    return assets, rejected
