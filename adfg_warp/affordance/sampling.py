"""Surface sampling for the affordance stage: area-weighted, seeded points + outward normals on a triangle mesh."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adfg_warp.errors import AssetError


@dataclass(frozen=True)
class SurfaceSamples:
    """Points sampled on a mesh surface, with the face each one lies on."""

    points: np.ndarray
    """Positions [m], shape [N, 3], float32."""
    normals: np.ndarray
    """Outward unit face normals at the points, shape [N, 3], float32."""
    face_index: np.ndarray
    """Index of the face each point was drawn from, shape [N], int64."""

    @property
    def point_count(self) -> int:
        return int(self.points.shape[0])


def check_mesh(vertices: np.ndarray, faces: np.ndarray, *, name: str = "mesh") -> tuple[np.ndarray, np.ndarray]:
    """Validate and convert a triangle mesh; returns (vertices [V, 3] float64, faces [F, 3] int64).

    Raises :class:`AssetError` naming ``name`` when shapes are wrong, values are not finite, indices are out of range
    or the surface has zero area.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or vertices.shape[0] < 3:
        raise AssetError(f"{name}: vertices must have shape [V>=3, 3], got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.shape[0] < 1:
        raise AssetError(f"{name}: faces must have shape [F>=1, 3] (triangles), got {faces.shape}")
    if not np.issubdtype(faces.dtype, np.integer):
        raise AssetError(f"{name}: faces must be integer vertex indices, got dtype {faces.dtype}")
    faces = faces.astype(np.int64)
    if not np.all(np.isfinite(vertices)):
        raise AssetError(f"{name}: vertices contain NaN or inf; repair the mesh before labelling it")
    if faces.min() < 0 or faces.max() >= vertices.shape[0]:
        raise AssetError(f"{name}: face indices must lie in [0, {vertices.shape[0] - 1}]")
    return vertices, faces


def face_areas_normals(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-face area [m^2], shape [F], and unit normal (counter-clockwise winding = outward), shape [F, 3]."""
    tri = vertices[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(cross, axis=1)
    normals = cross / np.maximum(norm, 1e-30)[:, None]
    return 0.5 * norm, normals


def sample_surface(vertices: np.ndarray, faces: np.ndarray, count: int, *, seed: int,
                   name: str = "mesh") -> SurfaceSamples:
    """Draw ``count`` points uniformly by area on the mesh surface.

    Args:
        vertices: [V, 3] vertex positions [m].
        faces: [F, 3] triangle indices, counter-clockwise seen from outside.
        count: number of points N (>= 1).
        seed: random seed; the same seed gives the same samples.
        name: what to call the mesh in error messages (file path or object id).
    """
    vertices, faces = check_mesh(vertices, faces, name=name)
    if count < 1:
        raise AssetError(f"{name}: sample count must be >= 1, got {count}")
    areas, normals = face_areas_normals(vertices, faces)
    total = float(areas.sum())
    if not total > 0.0:
        raise AssetError(f"{name}: the surface has zero area; the mesh is degenerate")
    rng = np.random.default_rng(seed)
    cdf = np.cumsum(areas) / total
    face_index = np.minimum(np.searchsorted(cdf, rng.random(count), side="right"), faces.shape[0] - 1)
    u = rng.random((count, 2))
    flip = u.sum(axis=1) > 1.0
    u[flip] = 1.0 - u[flip]
    tri = vertices[faces[face_index]]
    points = tri[:, 0] + u[:, :1] * (tri[:, 1] - tri[:, 0]) + u[:, 1:] * (tri[:, 2] - tri[:, 0])
    return SurfaceSamples(
        points=points.astype(np.float32),
        normals=normals[face_index].astype(np.float32),
        face_index=face_index.astype(np.int64),
    )
