"""Tiny labelled test shapes built from trimesh primitives (a seeded toy drill), independent of the generators."""

from __future__ import annotations

import numpy as np
import trimesh

from adfg_warp.objects.asset import ObjectAsset, PartLabel


def _part(mesh: trimesh.Trimesh, label: PartLabel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.asarray(mesh.vertices), np.asarray(mesh.faces), np.full(len(mesh.faces), int(label), dtype=np.int8)


def _merge(parts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    vertices, faces, labels, offset = [], [], [], 0
    for v, f, lab in parts:
        vertices.append(v)
        faces.append(f + offset)
        labels.append(lab)
        offset += len(v)
    return np.concatenate(vertices), np.concatenate(faces).astype(np.int64), np.concatenate(labels)


def toy_drill(seed: int) -> ObjectAsset:
    """A drill-like shape: body (OTHER) along +x, tilted cylindrical handle (GRASP) below it, a trigger box
    (FUNCTIONAL) on the handle's front, a battery block (OTHER) at the bottom. Sizes vary with ``seed``."""
    rng = np.random.default_rng(seed)
    length, height, width = rng.uniform(0.15, 0.22), rng.uniform(0.05, 0.07), rng.uniform(0.05, 0.065)
    radius, handle_len = rng.uniform(0.016, 0.022), rng.uniform(0.10, 0.14)
    tilt = np.deg2rad(rng.uniform(0.0, 20.0))
    body = trimesh.creation.box((length, width, height))
    chuck = trimesh.creation.cylinder(radius=0.35 * height, height=0.05, sections=24)
    chuck.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0)))
    chuck.apply_translation((0.5 * length + 0.025, 0.0, 0.0))
    hx = -0.2 * length
    rot = trimesh.transformations.rotation_matrix(-tilt, (0, 1, 0))
    handle = trimesh.creation.cylinder(radius=radius, height=handle_len, sections=24)
    handle.apply_translation((0.0, 0.0, -0.5 * handle_len))
    handle.apply_transform(rot)
    handle.apply_translation((hx, 0.0, -0.5 * height))
    axis = rot[:3, :3] @ np.array([0.0, 0.0, -1.0])
    forward = rot[:3, :3] @ np.array([1.0, 0.0, 0.0])
    trigger = trimesh.creation.box((0.014, 0.016, 0.03))
    trigger.apply_transform(rot)
    trigger.apply_translation(np.array([hx, 0.0, -0.5 * height]) + axis * 0.025 + forward * (radius + 0.006))
    battery = trimesh.creation.box((0.09, 0.07, 0.03))
    battery.apply_transform(rot)
    battery.apply_translation(np.array([hx, 0.0, -0.5 * height]) + axis * (handle_len + 0.015))
    vertices, faces, labels = _merge([_part(body, PartLabel.OTHER), _part(chuck, PartLabel.OTHER),
                                      _part(handle, PartLabel.GRASP), _part(trigger, PartLabel.FUNCTIONAL),
                                      _part(battery, PartLabel.OTHER)])
    vertices = vertices - 0.5 * (vertices.max(axis=0) + vertices.min(axis=0))
    return ObjectAsset(name=f"toy_drill_{seed:06d}", category="drill", vertices=vertices, faces=faces,
                       face_labels=labels, source="procedural", seed=seed)
