"""Object categories: the packaged ``configs/categories/<name>.yaml`` files loaded into frozen specs."""

from __future__ import annotations

import functools
from dataclasses import dataclass

from adfg_warp.config import config_path, load_yaml
from adfg_warp.errors import AssetError, ConfigError

CATEGORIES: tuple[str, ...] = ("drill", "flashlight", "stapler", "spray_bottle", "lotion_bottle")
"""Every category with a procedural generator and a packaged config, in a fixed order."""

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
"""Finger names a category may name as its functional finger (a hand spec maps them to its links)."""


@dataclass(frozen=True)
class CategorySpec:
    """One category's sizes, part names, functional finger and ingestion filter defaults."""

    name: str
    """Category name, e.g. ``"drill"``."""
    scale_low: float
    """S_low: smallest OBB largest extent [m]."""
    scale_high: float
    """S_high: largest OBB largest extent [m]."""
    functional_part: str
    """Name of the generator part that carries the FUNCTIONAL faces (e.g. ``"trigger"``)."""
    grasp_part: str
    """Name of the generator part whose faces are GRASP (e.g. ``"handle"``)."""
    other_parts: tuple[str, ...]
    """Generator parts labelled OTHER."""
    functional_finger: str
    """Finger that operates the functional part (one of :data:`FINGERS`)."""
    ingest_file_size_mb: tuple[float, float] | None
    """Default file-size window [MB] for ingestion; ``None`` disables the check."""
    ingest_face_count: tuple[int, int] | None
    """Default face-count window for ingestion (after cleaning); ``None`` disables the check."""
    generate_face_count: tuple[int, int]
    """Face-count window procedural meshes are built to stay in."""

    @property
    def part_names(self) -> tuple[str, ...]:
        """Every part name the category knows: functional, grasp, then the others."""
        return (self.functional_part, self.grasp_part, *self.other_parts)


def _pair(data: dict, key: str, path: str, kind: type, *, optional: bool = False):
    value = data.get(key)
    if value is None and optional:
        return None
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ConfigError(f"{path}: field {key!r} must be a list [low, high], got {value!r}")
    try:
        low, high = kind(value[0]), kind(value[1])
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: field {key!r} must hold two numbers, got {value!r}") from None
    if not 0 <= low < high:
        raise ConfigError(f"{path}: field {key!r} needs 0 <= low < high, got {value!r}")
    return low, high


def spec_from_dict(data: dict, *, source: str) -> CategorySpec:
    """Validate a category mapping (as read from YAML) and build its :class:`CategorySpec`."""
    for key in ("name", "scale_range", "parts", "functional_finger"):
        if key not in data:
            raise ConfigError(f"{source}: missing field {key!r}")
    parts = data["parts"]
    if not isinstance(parts, dict) or "functional" not in parts or "grasp" not in parts:
        raise ConfigError(f"{source}: field 'parts' must map 'functional' and 'grasp' (and optionally 'other') "
                          "to names")
    finger = str(data["functional_finger"])
    if finger not in FINGERS:
        raise ConfigError(f"{source}: functional_finger {finger!r} is not one of {', '.join(FINGERS)}")
    low, high = _pair(data, "scale_range", source, float)
    if low <= 0.0:
        raise ConfigError(f"{source}: scale_range must be positive metres, got {data['scale_range']!r}")
    ingest = data.get("ingest") or {}
    generate = data.get("generate") or {}
    face_window = _pair(generate, "face_count", f"{source}: generate", int, optional=True) or (2000, 20000)
    return CategorySpec(
        name=str(data["name"]),
        scale_low=low,
        scale_high=high,
        functional_part=str(parts["functional"]),
        grasp_part=str(parts["grasp"]),
        other_parts=tuple(str(p) for p in parts.get("other") or ()),
        functional_finger=finger,
        ingest_file_size_mb=_pair(ingest, "file_size_mb", f"{source}: ingest", float, optional=True),
        ingest_face_count=_pair(ingest, "face_count", f"{source}: ingest", int, optional=True),
        generate_face_count=face_window,
    )


@functools.cache
def load_category(name: str) -> CategorySpec:
    """The packaged spec of category ``name``; :class:`AssetError` naming the known categories when unknown."""
    if name not in CATEGORIES:
        raise AssetError(f"category {name!r} is unknown; use one of {', '.join(CATEGORIES)}")
    path = config_path("categories", f"{name}.yaml")
    spec = spec_from_dict(load_yaml(path), source=str(path))
    if spec.name != name:
        raise ConfigError(f"{path}: field 'name' is {spec.name!r}, expected {name!r} (the file name)")
    return spec
