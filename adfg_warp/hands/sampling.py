"""Hand collision-primitive geometry on the host (area, SDF, surface samples) and the hand's surface point set.

Primitive kinds are the spec's spellings (``sphere``, ``capsule``, ``box``; :class:`~adfg_warp.kernels.enums.PrimType`)
with the size conventions of docs/conventions.md, in the primitive's own frame. NumPy float64; deterministic by seed.
"""

from __future__ import annotations

import math

import numpy as np

from adfg_warp.errors import HandSpecError
from adfg_warp.hands.spec import HandSpec, Primitive
from adfg_warp.rotations import quat_to_matrix


def primitive_area(kind: str, size) -> float:
    """Surface area [m²] of a primitive given its conventions size vector."""
    r, h = float(size[0]), float(size[1])
    if kind == "sphere":
        return 4.0 * math.pi * r * r
    if kind == "capsule":
        return 4.0 * math.pi * r * r + 2.0 * math.pi * r * (2.0 * h)
    hx, hy, hz = (float(v) for v in size)
    return 8.0 * (hx * hy + hy * hz + hx * hz)


def primitive_sdf(kind: str, size, points: np.ndarray) -> np.ndarray:
    """Signed distance [m] of ``points [N, 3]`` (primitive frame) to a primitive; negative inside."""
    p = np.asarray(points, dtype=np.float64)
    if kind == "sphere":
        return np.linalg.norm(p, axis=1) - size[0]
    if kind == "capsule":
        z = np.clip(p[:, 2], -size[1], size[1])
        return np.linalg.norm(p - np.stack([0 * z, 0 * z, z], 1), axis=1) - size[0]
    d = np.abs(p) - np.asarray(size[:3], dtype=np.float64)
    outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
    inside = np.minimum(np.max(d, axis=1), 0.0)
    return outside + inside


def _unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def sample_primitive(kind: str, size, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` area-uniform points and outward normals on a primitive's surface (primitive frame)."""
    r, h = float(size[0]), float(size[1])
    if kind == "sphere":
        n = _unit_vectors(rng, count)
        return n * r, n
    if kind == "capsule":
        cyl_area, cap_area = 4.0 * math.pi * r * h, 4.0 * math.pi * r * r
        on_cyl = rng.random(count) < cyl_area / (cyl_area + cap_area)
        n = _unit_vectors(rng, count)
        theta = rng.random(count) * 2.0 * math.pi
        z = (rng.random(count) * 2.0 - 1.0) * h
        cyl_n = np.stack([np.cos(theta), np.sin(theta), np.zeros(count)], 1)
        cap_c = np.stack([np.zeros(count), np.zeros(count), np.where(n[:, 2] >= 0, h, -h)], 1)
        normals = np.where(on_cyl[:, None], cyl_n, n)
        points = np.where(on_cyl[:, None], cyl_n * r + np.stack([0 * z, 0 * z, z], 1), cap_c + n * r)
        return points, normals
    half = np.asarray(size[:3], dtype=np.float64)
    areas = np.array([half[1] * half[2], half[0] * half[2], half[0] * half[1]] * 2)
    face = rng.choice(6, size=count, p=areas / areas.sum())
    uv = rng.random((count, 3)) * 2.0 - 1.0
    points = uv * half
    normals = np.zeros((count, 3))
    axis = face % 3
    sign = np.where(face < 3, 1.0, -1.0)
    points[np.arange(count), axis] = sign * half[axis]
    normals[np.arange(count), axis] = sign
    return points, normals


def _largest_remainder(weights: np.ndarray, total: int, minimum: int) -> np.ndarray:
    counts = np.full(len(weights), minimum, dtype=np.int64)
    rest = total - counts.sum()
    if rest <= 0:
        return counts
    share = weights / weights.sum() * rest
    counts += np.floor(share).astype(np.int64)
    left = rest - int(np.floor(share).sum())
    order = np.argsort(-(share - np.floor(share)), kind="stable")
    counts[order[:left]] += 1
    return counts


def _prim_matrix(prim: Primitive) -> tuple[np.ndarray, np.ndarray]:
    return quat_to_matrix(prim.quat), np.asarray(prim.xyz, dtype=np.float64)


def sample_surface(spec: HandSpec, *, point_density: float | None = None, point_count: int | None = None,
                   seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface samples of a hand: ``(link [P] int32, local [P, 3], normal [P, 3])`` in link frames.

    Points are area-uniform on each primitive; a primitive with its own ``point_count`` gets exactly that many, the
    others share ``point_density`` [1/m²] or a ``point_count`` total (the spec's ``surface`` settings by default), at
    least ``min_per_primitive`` each; points lying inside another primitive
    of the same link (deeper than 0.1 mm) are dropped. Links with explicit surface samples use those instead.
    """
    rng = np.random.default_rng(seed)
    prims = [(li, p) for li, link in enumerate(spec.links) if link.surface_points is None for p in link.collision]
    density = spec.surface.density if point_density is None else float(point_density)
    count = spec.surface.count if point_count is None and point_density is None else point_count
    if density <= 0 or (count is not None and count <= 0):
        raise HandSpecError(f"{spec.source}: surface point density/count must be > 0 (got {density}, {count})")
    areas = np.array([primitive_area(p.type, p.size) for _, p in prims])
    minimum = spec.surface.min_per_primitive
    fixed = np.array([p.point_count is not None for _, p in prims], dtype=bool)
    counts = np.array([p.point_count or 0 for _, p in prims], dtype=np.int64)
    free = ~fixed
    if count is not None:
        if free.any():
            counts[free] = _largest_remainder(areas[free], max(int(count) - int(counts[fixed].sum()), 0), minimum)
    else:
        counts[free] = np.maximum(np.round(areas[free] * density).astype(np.int64), minimum)
    links, locals_, normals = [], [], []
    for (li, prim), n in zip(prims, counts):
        if n == 0:
            continue
        pts, nrm = sample_primitive(prim.type, prim.size, int(n), rng)
        rot, pos = _prim_matrix(prim)
        pts, nrm = pts @ rot.T + pos, nrm @ rot.T
        keep = np.ones(len(pts), dtype=bool)
        for other in spec.links[li].collision:
            if other is prim:
                continue
            orot, opos = _prim_matrix(other)
            keep &= primitive_sdf(other.type, other.size, (pts - opos) @ orot) > -1e-4
        links.append(np.full(int(keep.sum()), li, dtype=np.int32))
        locals_.append(pts[keep])
        normals.append(nrm[keep])
    for li, link in enumerate(spec.links):
        if link.surface_points is not None:
            links.append(np.full(len(link.surface_points), li, dtype=np.int32))
            locals_.append(np.asarray(link.surface_points, dtype=np.float64).reshape(-1, 3))
            normals.append(np.asarray(link.surface_normals, dtype=np.float64).reshape(-1, 3))
    if not links:
        return np.zeros(0, np.int32), np.zeros((0, 3)), np.zeros((0, 3))
    return np.concatenate(links), np.concatenate(locals_), np.concatenate(normals)

