"""Template annotation: part regions (boxes, spheres, capsules) in YAML → per-face labels; label file I/O.

Formats (see docs/affordance.md):

* **Regions YAML** — a mapping with ``regions:`` (a list applied in order, later regions override earlier ones) and an
  optional ``default:`` label (``other`` when absent). Each region has ``label`` (``functional``/``grasp``/``other``)
  and ``shape`` with its parameters in the template's canonical frame [m]:
  ``box`` (``center``, ``half_extents``, optional ``rotation`` quaternion ``[x, y, z, w]``),
  ``sphere`` (``center``, ``radius``), ``capsule`` (``a``, ``b`` segment end points, ``radius``).
* **Face labels** ``.npz`` — ``face_labels [F] int8`` (:class:`PartLabel` values) for the faces of one mesh.
* **Point labels** ``.npz`` — ``points [N, 3]``, ``point_labels [N]`` and optionally ``normals [N, 3]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from adfg_warp.affordance.sampling import check_mesh
from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.rotations import quat_to_matrix

_LABEL_NAMES = {"other": PartLabel.OTHER, "grasp": PartLabel.GRASP, "grasping": PartLabel.GRASP,
                "functional": PartLabel.FUNCTIONAL, "func": PartLabel.FUNCTIONAL}
SHAPES = ("box", "sphere", "capsule")
"""Region primitive kinds accepted in a regions YAML."""


@dataclass(frozen=True)
class Region:
    """One labelled primitive of a regions file, in the template's canonical frame."""

    label: PartLabel
    shape: str
    """``box``, ``sphere`` or ``capsule``."""
    center: np.ndarray
    """Box/sphere centre [m], shape [3]; for a capsule the segment midpoint."""
    size: np.ndarray
    """Box: half extents [m], shape [3]; sphere: ``(radius, 0, 0)``; capsule: ``(radius, 0, 0)``."""
    rotation: np.ndarray
    """Box frame → template frame rotation matrix, shape [3, 3] (identity for sphere/capsule)."""
    segment: np.ndarray
    """Capsule end points [m], shape [2, 3] (zeros for box/sphere)."""

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Boolean mask [N] of the points [N, 3] inside (or on) the primitive."""
        points = np.asarray(points, dtype=np.float64)
        if self.shape == "sphere":
            return np.linalg.norm(points - self.center, axis=1) <= self.size[0]
        if self.shape == "box":
            local = (points - self.center) @ self.rotation  # R^T (p - c), row-vector form
            return np.all(np.abs(local) <= self.size, axis=1)
        a, b = self.segment
        ab = b - a
        t = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-30), 0.0, 1.0)
        return np.linalg.norm(points - (a + t[:, None] * ab), axis=1) <= self.size[0]


def parse_label(value, *, where: str) -> PartLabel:
    """A :class:`PartLabel` from a name (``functional``, ``grasp``, ``other``) or its integer value."""
    if isinstance(value, str) and value.strip().lower() in _LABEL_NAMES:
        return _LABEL_NAMES[value.strip().lower()]
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and int(value) in (0, 1, 2):
        return PartLabel(int(value))
    raise AssetError(f"{where}: label {value!r} is not one of functional, grasp, other (or 2, 1, 0)")


def _vec(region: dict, key: str, where: str, length: int = 3) -> np.ndarray:
    if key not in region:
        raise AssetError(f"{where}: missing field {key!r}")
    try:
        out = np.asarray(region[key], dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise AssetError(f"{where}.{key}: expected a list of {length} numbers, got {region[key]!r}") from None
    if out.shape != (length,) or not np.all(np.isfinite(out)):
        raise AssetError(f"{where}.{key}: expected {length} finite numbers, got {region[key]!r}")
    return out


def _positive(region: dict, key: str, where: str) -> float:
    if key not in region:
        raise AssetError(f"{where}: missing field {key!r}")
    try:
        value = float(region[key])
    except (TypeError, ValueError):
        raise AssetError(f"{where}.{key}: expected a positive number [m], got {region[key]!r}") from None
    if not value > 0.0 or not np.isfinite(value):
        raise AssetError(f"{where}.{key}: expected a positive number [m], got {region[key]!r}")
    return value


def _quat_matrix(q: np.ndarray, where: str) -> np.ndarray:
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        raise AssetError(f"{where}.rotation: quaternion [x, y, z, w] must be non-zero")
    return quat_to_matrix(q / norm, normalize=False)


def parse_regions(data: dict, *, source: str = "regions") -> tuple[list[Region], PartLabel]:
    """Parse a regions mapping (the content of a regions YAML); returns (regions in order, default label)."""
    if not isinstance(data, dict):
        raise AssetError(f"{source}: expected a mapping with a 'regions' list, got {type(data).__name__}")
    unknown = set(data) - {"regions", "default", "template", "category"}
    if unknown:
        raise AssetError(f"{source}: unknown top-level key(s) {sorted(unknown)}; "
                         "allowed: regions, default, template, category")
    items = data.get("regions")
    if not isinstance(items, list) or not items:
        raise AssetError(f"{source}: 'regions' must be a non-empty list of primitives (box, sphere, capsule)")
    default = parse_label(data.get("default", "other"), where=f"{source}.default")
    regions = []
    for index, item in enumerate(items):
        where = f"{source}.regions[{index}]"
        if not isinstance(item, dict):
            raise AssetError(f"{where}: expected a mapping with label and shape")
        shape = str(item.get("shape", "")).lower()
        if shape not in SHAPES:
            raise AssetError(f"{where}.shape: {item.get('shape')!r} is not one of {', '.join(SHAPES)}")
        label = parse_label(item.get("label"), where=f"{where}.label")
        rotation = np.eye(3)
        segment = np.zeros((2, 3))
        if shape == "box":
            center = _vec(item, "center", where)
            size = _vec(item, "half_extents", where)
            if np.any(size <= 0):
                raise AssetError(f"{where}.half_extents: all three must be positive [m], got {size.tolist()}")
            if "rotation" in item:
                rotation = _quat_matrix(_vec(item, "rotation", where, 4), where)
        elif shape == "sphere":
            center = _vec(item, "center", where)
            size = np.array([_positive(item, "radius", where), 0.0, 0.0])
        else:
            segment = np.stack([_vec(item, "a", where), _vec(item, "b", where)])
            center = segment.mean(axis=0)
            size = np.array([_positive(item, "radius", where), 0.0, 0.0])
        regions.append(Region(label=label, shape=shape, center=center, size=size, rotation=rotation, segment=segment))
    return regions, default


def load_regions(path: str | Path) -> tuple[list[Region], PartLabel]:
    """Read a regions YAML file; raises :class:`AssetError` naming the file on any problem."""
    path = Path(path)
    if not path.is_file():
        raise AssetError(f"{path}: regions file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise AssetError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    return parse_regions(data, source=str(path))


def label_points(points: np.ndarray, regions: list[Region], default: PartLabel = PartLabel.OTHER) -> np.ndarray:
    """:class:`PartLabel` per point, shape [N] int8, from regions applied in order (later regions win)."""
    labels = np.full(np.asarray(points).shape[0], int(default), dtype=np.int8)
    for region in regions:
        labels[region.contains(points)] = int(region.label)
    return labels


def load_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(vertices [V, 3] float64, faces [F, 3] int64) of a mesh file readable by trimesh (OBJ, STL, PLY, GLB …)."""
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise AssetError(f"{path}: mesh file not found")
    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise AssetError(f"{path}: cannot read mesh ({exc.__class__.__name__}: {exc})") from None
    if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
        raise AssetError(f"{path}: no triangles found; export the template as a triangle mesh")
    return check_mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces), name=str(path))


def annotate_from_regions(asset_or_mesh_path: ObjectAsset | str | Path, regions_yaml: str | Path | dict) -> np.ndarray:
    """Per-face labels of a template from part regions; a face takes the label of the last region holding its centroid.

    Args:
        asset_or_mesh_path: an :class:`ObjectAsset` or the path of a mesh file, in the template's canonical frame.
        regions_yaml: path of a regions YAML file, or its already-parsed mapping.

    Returns:
        :class:`PartLabel` per face, shape [F] int8.
    """
    if isinstance(asset_or_mesh_path, ObjectAsset):
        asset = asset_or_mesh_path
        vertices, faces = check_mesh(asset.vertices, asset.faces, name=asset.name)
    else:
        vertices, faces = load_mesh(asset_or_mesh_path)
    if isinstance(regions_yaml, dict):
        regions, default = parse_regions(regions_yaml)
    else:
        regions, default = load_regions(regions_yaml)
    labels = label_points(vertices[faces].mean(axis=1), regions, default)
    if not np.any(labels == PartLabel.FUNCTIONAL):
        source = regions_yaml if not isinstance(regions_yaml, dict) else "regions"
        raise AssetError(f"{source}: no face centroid lies inside a functional region; enlarge or move the region")
    return labels


def labels_from_asset(asset: ObjectAsset) -> np.ndarray:
    """The face labels a procedural asset carries, shape [F] int8; :class:`AssetError` when it has none."""
    if asset.face_labels is None:
        raise AssetError(f"{asset.name}: asset has no face labels; annotate it with --from-regions or transfer labels")
    labels = np.asarray(asset.face_labels)
    if labels.shape != (asset.faces.shape[0],):
        raise AssetError(f"{asset.name}: face_labels has shape {labels.shape}, expected [{asset.faces.shape[0]}]")
    if not np.all(np.isin(labels, (0, 1, 2))):
        raise AssetError(f"{asset.name}: face_labels must hold PartLabel values 0, 1, 2")
    return labels.astype(np.int8)


def save_face_labels(path: str | Path, face_labels: np.ndarray, **meta) -> Path:
    """Write ``face_labels [F] int8`` (plus string metadata) to an ``.npz`` file; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    extras = {f"meta_{key}": np.asarray(str(value)) for key, value in meta.items()}
    np.savez_compressed(path, face_labels=np.asarray(face_labels, dtype=np.int8), **extras)
    return path


def load_face_labels(path: str | Path, face_count: int | None = None) -> np.ndarray:
    """Read ``face_labels`` from an ``.npz``; checks the count against ``face_count`` when given."""
    path = Path(path)
    if not path.is_file():
        raise AssetError(f"{path}: label file not found")
    try:
        with np.load(path) as data:
            if "face_labels" not in data:
                raise AssetError(f"{path}: no 'face_labels' array; write it with save_face_labels")
            labels = np.asarray(data["face_labels"])
    except (OSError, ValueError) as exc:
        raise AssetError(f"{path}: not a readable .npz ({exc})") from None
    if labels.ndim != 1 or (face_count is not None and labels.shape[0] != face_count):
        raise AssetError(f"{path}: face_labels has shape {labels.shape}, expected [{face_count}] (one per mesh face)")
    if not np.all(np.isin(labels, (0, 1, 2))):
        raise AssetError(f"{path}: face_labels must hold PartLabel values 0, 1, 2")
    return labels.astype(np.int8)
