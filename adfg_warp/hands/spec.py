"""Hand specs: load (built-in name or YAML path), save and list them; the public face of the spec room.

The dataclasses live in ``hands/spec_types.py``, the parsing and checks in ``hands/spec_parse.py``; every name is
importable from here. The YAML schema is documented in ``docs/hands.md``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

from adfg_warp.config import config_path
from adfg_warp.errors import HandSpecError
from adfg_warp.hands.spec_parse import spec_from_dict, validate
from adfg_warp.hands.spec_types import *  # noqa: F403 (the dataclasses, re-exported)
from adfg_warp.hands.spec_types import HandSpec, LinkPoint
from adfg_warp.hands.spec_types import __all__ as _types

__all__ = [*_types, "list_builtin_hands", "load_hand_spec", "resolve_hand_path", "save_hand_spec", "spec_from_dict",
           "spec_from_attrs", "spec_to_dict", "validate"]


def list_builtin_hands() -> list[str]:
    """Names of the hand specs shipped in ``configs/hands/`` (files ending in ``.yaml`` not starting with ``_``)."""
    folder = config_path("hands")
    return sorted(p.stem for p in folder.glob("*.yaml")
                  if not p.stem.startswith("_") and not p.stem.endswith("_anchors"))


def resolve_hand_path(name_or_path: str | Path) -> Path:
    """A built-in hand name (``shadow``) or a path to a YAML spec → the YAML path."""
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or "/" in text or "\\" in text:
        path = Path(text)
        if not path.is_file():
            raise HandSpecError(f"{path}: hand spec file not found")
        return path
    path = config_path("hands", f"{text}.yaml")
    if not path.is_file():
        raise HandSpecError(f"hand {text!r}: no built-in hand of that name; "
                            f"built-in: {', '.join(list_builtin_hands())} "
                            "(or pass a path to a .yaml spec)")
    return path


def load_hand_spec(name_or_path: str | Path) -> HandSpec:
    """Load a built-in hand by name (``"shadow"``, ``"allegro"``) or a YAML spec by path; validates."""
    path = resolve_hand_path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise HandSpecError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise HandSpecError(f"{path}: expected a YAML mapping at the top level")
    return spec_from_dict(data, source=str(path))


def spec_from_attrs(attrs, path: str | Path) -> HandSpec:
    """The hand spec a dataset records in its root attribute ``hand_spec``: JSON as ``synth`` writes it (read as
    JSON, so a number such as ``2e-06`` stays a number; YAML 1.1 would read it as a string), else YAML (a file
    written with a YAML spec)."""
    text = attrs["hand_spec"]
    try:
        data = json.loads(text)
    except ValueError:
        data = yaml.safe_load(text)
    return spec_from_dict(data, source=f"{path}:/hand_spec")


def _point_dict(p: LinkPoint, normal_key: str = "normal") -> dict:
    out = {"link": p.link, "xyz": [float(v) for v in p.xyz]}
    if p.normal is not None:
        out[normal_key] = [float(v) for v in p.normal]
    return out


def spec_to_dict(spec: HandSpec) -> dict:
    """The YAML mapping of a spec (inverse of :func:`spec_from_dict`; orientations written as quaternions)."""
    links = {}
    for link in spec.links:
        entry: dict[str, Any] = {}
        if link.collision:
            entry["collision"] = [
                {"type": p.type, "size": [float(v) for v in p.size[: {"sphere": 1, "capsule": 2, "box": 3}[p.type]]],
                 "xyz": [float(v) for v in p.xyz], "quat": [float(v) for v in p.quat],
                 **({"points": p.point_count} if p.point_count is not None else {})} for p in link.collision]
        if link.surface_points is not None:
            entry["surface"] = {"points": [list(map(float, v)) for v in link.surface_points],
                                "normals": [list(map(float, v)) for v in link.surface_normals]}
        links[link.name] = entry
    joints = []
    for j in spec.joints:
        entry = {"name": j.name, "type": j.type, "parent": j.parent, "child": j.child,
                 "xyz": [float(v) for v in j.xyz], "quat": [float(v) for v in j.quat]}
        if j.movable:
            entry["axis"] = [float(v) for v in j.axis]
            entry["limits"] = [float(j.lower), float(j.upper)]
        if j.mimic is not None:
            entry["mimic"] = {"joint": j.mimic.joint, "scale": j.mimic.scale, "offset": j.mimic.offset}
        joints.append(entry)
    surface = {"density": spec.surface.density, "min_per_primitive": spec.surface.min_per_primitive}
    if spec.surface.count is not None:
        surface["count"] = spec.surface.count
    return {
        "name": spec.name, "description": spec.description, "root": spec.root, "surface": surface,
        "links": links, "joints": joints, "collision_ignore": [list(p) for p in spec.collision_ignore],
        "anchors": {"grasp": [_point_dict(p) for p in spec.anchor_grasp]},
        "functional": {f.name: {"anchors": [_point_dict(p) for p in f.anchors],
                                "gf": [{"name": g.name, "from": _point_dict(g.start), "to": _point_dict(g.end)}
                                       for g in f.gf],
                                "fa": _point_dict(f.fa, "dir")} for f in spec.functional},
        "contacts": [_point_dict(p) for p in spec.contacts],
        "flexion": {n: s for n, s in spec.flexion},
    }


def save_hand_spec(spec: HandSpec, path: str | Path) -> Path:
    """Write ``spec`` as YAML (loadable with :func:`load_hand_spec`); the folder is created if missing."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = spec_to_dict(spec)
    if spec.synthesis:  # not part of spec_to_dict: datasets record the merged synthesis config instead
        data["synthesis"] = spec.synthesis
    path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120))
    return path
