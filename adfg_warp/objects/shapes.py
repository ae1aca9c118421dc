"""Solid building blocks for the procedural generators (manifold3d) and the labelled union of named parts.

Every block is a watertight ``manifold3d.Manifold`` in metres. A generator builds named :class:`Part` s, and
:func:`assemble` unions them, keeps per-face provenance through the boolean (manifold3d's ``originalID`` runs), and
turns provenance into :class:`~adfg_warp.objects.asset.PartLabel` s: every face of the grasp part is GRASP, faces of
the functional part whose outward normal lies within a cone around the part's press direction are FUNCTIONAL (its
remaining faces OTHER), everything else is OTHER.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import manifold3d as m3d
import numpy as np

from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import PartLabel


def superellipse(a: float, b: float, exponent: float, count: int = 32, *, phase: float = 0.5) -> np.ndarray:
    """Closed 2-D superellipse ``|x/a|^n + |y/b|^n = 1`` (n=2 ellipse, n→∞ rectangle), shape [count, 2], CCW.

    Samples sit at parameter ``t = 2π (k + phase) / count``; the default half-step phase keeps samples off the
    symmetry planes, where unions with other symmetric parts would otherwise cut through existing vertices and
    leave sliver triangles.
    """
    t = 2.0 * math.pi * (np.arange(count) + phase) / count
    c, s = np.cos(t), np.sin(t)
    power = 2.0 / exponent
    return np.stack([a * np.sign(c) * np.abs(c) ** power, b * np.sign(s) * np.abs(s) ** power], axis=1)


def loft(sections: list[tuple[np.ndarray, float]], *, axis: str = "z") -> m3d.Manifold:
    """Convex solid through 2-D sections: ``[(points [n, 2], height), ...]``, stacked along ``axis``.

    The solid is the convex hull of the placed sections, so sections should be convex and ordered; for axis
    ``"x"`` a section's 2-D coordinates are (y, z), for ``"y"`` they are (z, x) (cyclic), for ``"z"`` (x, y).
    """
    points = []
    for pts, h in sections:
        pts = np.asarray(pts, dtype=np.float64)
        col = np.full((len(pts), 1), float(h))
        if axis == "z":
            points.append(np.hstack([pts, col]))
        elif axis == "x":
            points.append(np.hstack([col, pts]))
        elif axis == "y":
            points.append(np.hstack([pts[:, 1:2], col, pts[:, 0:1]]))
        else:
            raise ValueError(f"axis must be x, y or z, got {axis!r}")
    return m3d.Manifold.hull_points(np.vstack(points))


def rounded_box(size: tuple[float, float, float], radius: float, *, segments: int = 12) -> m3d.Manifold:
    """Box of full size ``size`` [m] centred at the origin with all edges rounded by ``radius`` [m]."""
    half = np.asarray(size, dtype=np.float64) / 2.0
    r = float(min(radius, *(half * 0.999)))
    if r <= 1e-6:
        return m3d.Manifold.cube(tuple(size), center=True)
    sphere = m3d.Manifold.sphere(r, segments)
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)
    corners = [sphere.translate(tuple(sx * (half - r))) for sx in signs]
    return m3d.Manifold.batch_hull(corners)


def capsule_hull(points: np.ndarray, radius: float, *, segments: int = 16) -> m3d.Manifold:
    """Convex hull of spheres of ``radius`` [m] centred at ``points`` [k, 3]."""
    sphere = m3d.Manifold.sphere(float(radius), segments)
    return m3d.Manifold.batch_hull([sphere.translate(tuple(map(float, p))) for p in np.asarray(points)])


def rotation_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """3×3 rotation by ``angle`` [rad] about unit ``axis`` [3] (Rodrigues)."""
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def transformed(solid: m3d.Manifold, rotation: np.ndarray, translation) -> m3d.Manifold:
    """``solid`` rotated by the 3×3 ``rotation`` then translated by ``translation`` [3] (both in metres)."""
    mat = np.hstack([np.asarray(rotation, dtype=np.float64), np.asarray(translation, dtype=np.float64).reshape(3, 1)])
    return solid.transform(mat)


def _altitude(vertices: np.ndarray, tri: tuple[int, int, int]) -> float:
    p = vertices[list(tri)]
    edges = np.linalg.norm(p - np.roll(p, 1, axis=0), axis=1)
    return float(np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0])) / max(edges.max(), 1e-300))


def collapse_short_edges(vertices: np.ndarray, faces: np.ndarray, face_part: np.ndarray, *, length: float = 1e-6,
                         passes: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge the end points of edges shorter than ``length`` [m] (needle slivers left by booleans).

    An edge is collapsed to its midpoint only when the link condition holds (its end points share exactly the two
    opposite vertices of its two faces), which keeps a closed 2-manifold closed; its two faces are removed.
    Returns new ``vertices [V', 3]``, ``faces [F', 3]`` and ``face_part [F']`` (unreferenced vertices dropped).
    """
    vertices = vertices.copy()
    faces = faces.copy()
    alive = np.ones(len(faces), dtype=bool)
    for _ in range(passes):
        live = np.flatnonzero(alive)
        tri = vertices[faces[live]]
        edge_len = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)  # edge k runs from vertex k to k+1
        short = np.argwhere(edge_len < length)
        if len(short) == 0:
            break
        vertex_faces: dict[int, set[int]] = {}
        for i in live:
            for v in faces[i]:
                vertex_faces.setdefault(int(v), set()).add(int(i))
        touched: set[int] = set()
        changed = False
        for row, k in short[np.argsort(edge_len[short[:, 0], short[:, 1]])]:
            i = int(live[row])
            if not alive[i]:
                continue
            u, v = int(faces[i, k]), int(faces[i, (k + 1) % 3])
            if u in touched or v in touched:
                continue
            shared = vertex_faces[u] & vertex_faces[v]
            ring_u = {int(w) for f in vertex_faces[u] for w in faces[f]} - {u, v}
            ring_v = {int(w) for f in vertex_faces[v] for w in faces[f]} - {u, v}
            opposite = {int(w) for f in shared for w in faces[f]} - {u, v}
            if len(shared) != 2 or ring_u & ring_v != opposite or len(opposite) != 2:
                continue
            vertices[u] = 0.5 * (vertices[u] + vertices[v])
            for f in vertex_faces[v] - shared:
                faces[f][faces[f] == v] = u
            for f in shared:
                alive[f] = False
            touched |= {u, v} | ring_u | ring_v
            changed = True
        if not changed:
            break
    faces, face_part = faces[alive], face_part[alive]
    used = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return vertices[used], remap[faces], face_part


def flip_caps(vertices: np.ndarray, faces: np.ndarray, face_part: np.ndarray, *, altitude: float = 1e-6,
              passes: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Remove cap slivers left by booleans by flipping their longest edge; the surface and vertices are unchanged.

    A face whose smallest altitude is below ``altitude`` [m] has its longest edge ``a→b`` replaced by the edge
    between its opposite vertex and the neighbour's, when that makes both new faces thicker; winding and the closed
    2-manifold property are preserved (the new edge must not exist yet). Both new faces take the neighbour's part.
    Returns new ``faces [F, 3]`` and ``face_part [F]``.
    """
    faces = faces.copy()
    face_part = face_part.copy()
    for _ in range(passes):
        tri = vertices[faces]
        edge_len = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2)  # edge k runs from vertex k-1 to k
        cross = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        alt = cross / np.maximum(edge_len.max(axis=1), 1e-300)
        bad = np.flatnonzero(alt < altitude)
        if len(bad) == 0:
            break
        directed = {(int(f[k]), int(f[(k + 1) % 3])): i for i, f in enumerate(faces) for k in range(3)}
        undirected = {tuple(sorted(e)) for e in directed}
        changed = False
        for i in bad[np.argsort(alt[bad])]:
            f = [int(v) for v in faces[i]]
            if _altitude(vertices, tuple(f)) >= altitude:
                continue
            lens = [np.linalg.norm(vertices[f[(k + 1) % 3]] - vertices[f[k]]) for k in range(3)]
            k = int(np.argmax(lens))
            a, b, c = f[k], f[(k + 1) % 3], f[(k + 2) % 3]
            j = directed.get((b, a))
            if j is None or j == i:
                continue
            g = [int(v) for v in faces[j]]
            d = next(v for v in g if v not in (a, b))
            if tuple(sorted((c, d))) in undirected or c == d:
                continue
            new_f, new_g = (c, a, d), (c, d, b)
            before = min(_altitude(vertices, tuple(f)), _altitude(vertices, tuple(g)))
            if min(_altitude(vertices, new_f), _altitude(vertices, new_g)) <= before:
                continue
            for face in (f, g):
                for m in range(3):
                    directed.pop((face[m], face[(m + 1) % 3]), None)
            undirected.discard(tuple(sorted((a, b))))
            undirected.add(tuple(sorted((c, d))))
            faces[i], faces[j] = new_f, new_g
            face_part[i] = face_part[j]
            for index, face in ((i, new_f), (j, new_g)):
                for m in range(3):
                    directed[(face[m], face[(m + 1) % 3])] = index
            changed = True
        if not changed:
            break
    return faces, face_part


@dataclass
class Part:
    """A named solid of a generated object and how its faces are labelled."""

    name: str
    """Part name as listed in the category config (``trigger``, ``handle``, ...)."""
    solid: m3d.Manifold
    """The part's solid [m]."""
    label: PartLabel = PartLabel.OTHER
    """Label of the part's surviving faces (FUNCTIONAL parts are filtered by :attr:`press_dir`)."""
    press_dir: np.ndarray | None = None
    """For a FUNCTIONAL part: the outward normal of its contact face [3]; faces within ``press_cos`` of it are
    FUNCTIONAL, the rest OTHER."""
    press_cos: float = 0.5
    """Cosine of the half-angle of the FUNCTIONAL cone around ``press_dir``."""


def assemble(parts: list[Part], *,
             refine_faces: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Union of ``parts``, optionally refined: edges longer than that of an equilateral triangle tiling the surface
    with ``refine_faces`` faces are split (small detail triangles stay as they are).

    Returns ``vertices [V, 3] float64``, ``faces [F, 3] int64`` (CCW from outside), ``face_labels [F] int8`` and
    ``face_part [F] int16`` (index into ``parts`` of the part each face came from).
    """
    originals = []
    id_to_part: dict[int, int] = {}
    for index, part in enumerate(parts):
        solid = part.solid.as_original()
        if solid.is_empty():
            raise AssetError(f"generator part {part.name!r} is empty; check its size parameters")
        id_to_part[int(solid.original_id())] = index
        originals.append(solid)
    union = m3d.Manifold.batch_boolean(originals, m3d.OpType.Add)
    if union.status() != m3d.Error.NoError:
        raise AssetError(f"union of parts {[p.name for p in parts]} failed: {union.status()}")
    if refine_faces is not None:
        edge = math.sqrt(union.surface_area() / (refine_faces * math.sqrt(3.0) / 4.0))
        union = union.refine_to_length(edge)
    mesh = union.to_mesh()
    vertices = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    run_index = np.asarray(mesh.run_index, dtype=np.int64)
    run_ids = np.asarray(mesh.run_original_id, dtype=np.int64)
    face_part = np.full(len(faces), -1, dtype=np.int16)
    for k, orig in enumerate(run_ids):
        face_part[run_index[k] // 3 : run_index[k + 1] // 3] = id_to_part.get(int(orig), -1)
    if np.any(face_part < 0):
        raise AssetError("union produced faces without a source part; report this generator seed")
    vertices, faces, face_part = collapse_short_edges(vertices, faces, face_part)
    faces, face_part = flip_caps(vertices, faces, face_part)
    tri = vertices[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    labels = np.zeros(len(faces), dtype=np.int8)
    for index, part in enumerate(parts):
        mask = face_part == index
        if part.label == PartLabel.FUNCTIONAL and part.press_dir is not None:
            d = np.asarray(part.press_dir, dtype=np.float64)
            d = d / np.linalg.norm(d)
            cone = normals @ d >= part.press_cos
            labels[mask & cone] = PartLabel.FUNCTIONAL
        else:
            labels[mask] = int(part.label)
    return vertices, faces, labels, face_part
