"""Canonical object frame (OBB axes, deterministic signs), mesh health report, and part axes GF / FA.

The canonical frame is shared by procedural generation and ingestion:

1. the minimum-volume oriented bounding box (trimesh's ``oriented_bounds``) gives three axes and the box centre;
2. the axes are ordered by box extent, largest first (x = longest side, z = shortest);
3. the signs of x and y are chosen so that the area-weighted third moment of the surface along the axis is
   positive (the heavier tail of the shape points to +x, +y); when that moment is negligible (a symmetric shape)
   the sign makes the vertex farthest from the centre along the axis positive;
4. z = x × y (right-handed), and the origin is the box centre.

An object's largest extent is then ``max(vertices.max(0) - vertices.min(0))`` in this frame.
"""

from __future__ import annotations

import numpy as np
import trimesh

from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import ObjectAsset, PartLabel

_MOMENT_EPS = 1e-4
"""Relative size of a third moment below which the sign falls back to the extreme vertex."""


def face_areas_normals(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-face area [m²] shape [F], unit outward normal [F, 3] (zero for degenerate faces) and centroid [F, 3]."""
    tri = vertices[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(cross, axis=1)
    normals = np.divide(cross, norm[:, None], out=np.zeros_like(cross), where=norm[:, None] > 0)
    return 0.5 * norm, normals, tri.mean(axis=1)


def _axis_sign(coord: np.ndarray, weight: np.ndarray, vertex_coord: np.ndarray, scale: float) -> float:
    moment = float(np.sum(weight * coord**3) / max(float(np.sum(weight)), 1e-30))
    if abs(moment) > _MOMENT_EPS * scale**3:
        return 1.0 if moment > 0 else -1.0
    high, low = float(vertex_coord.max()), float(-vertex_coord.min())
    return 1.0 if high >= low else -1.0


def canonical_transform(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The 4×4 rigid transform that maps ``vertices`` [V, 3] into the canonical frame (see the module docstring)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    to_origin, extents = trimesh.bounds.oriented_bounds(vertices, ordered=False)
    rotation = np.asarray(to_origin[:3, :3])
    # Rows of rotation are the OBB axes; order them by extent, largest first (stable for ties).
    order = np.argsort(-np.asarray(extents), kind="stable")
    axes = rotation[order]
    centre_local = np.asarray(to_origin[:3, 3])[order]  # OBB frame: box centred at the origin
    local = vertices @ axes.T + centre_local
    areas, _, centroids = face_areas_normals(vertices, faces)
    c_local = centroids @ axes.T + centre_local
    scale = float(np.max(np.asarray(extents)))
    signs = np.ones(3)
    for k in range(2):
        signs[k] = _axis_sign(c_local[:, k], areas, local[:, k], scale)
    axes = axes * signs[:, None]
    axes[2] = np.cross(axes[0], axes[1])
    transform = np.eye(4)
    transform[:3, :3] = axes
    # Box centre in the input frame: the OBB's own transform maps it to the origin.
    centre = -np.asarray(to_origin[:3, :3]).T @ np.asarray(to_origin[:3, 3])
    transform[:3, 3] = -axes @ centre
    return transform


def apply_transform(vertices: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """``vertices`` [V, 3] mapped by the 4×4 rigid ``transform``."""
    return vertices @ transform[:3, :3].T + transform[:3, 3]


def mesh_report(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """Health of a triangle mesh [m]: closed edges, winding, components and their overlap, signed volume, area.

    ``closed``: every edge is shared by exactly two faces. ``components_overlap``: two closed connected components
    share volume (a self-intersecting assembly of primitives, or one shell inside another); ``None`` when some
    component is open, so the test cannot be made; a single component crossing itself is not detected.
    ``watertight``: closed, consistently wound and no overlap, i.e. the faces bound one solid whose signed volume,
    centre of mass and inside test can be trusted as they are.
    """
    mesh = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    edges = np.sort(mesh.edges, axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    labels = trimesh.graph.connected_component_labels(mesh.face_adjacency, node_count=len(faces))
    component_count = int(labels.max()) + 1 if len(labels) else 0
    closed = bool(mesh.is_watertight)
    winding = bool(mesh.is_winding_consistent)
    overlap = components_overlap(vertices, faces, labels) if component_count > 1 else False
    return {
        "watertight": bool(closed and winding and overlap is False),
        "closed": closed,
        "winding_consistent": winding,
        "component_count": component_count,
        "components_overlap": overlap,
        "boundary_edge_count": int(np.sum(counts == 1)),
        "nonmanifold_edge_count": int(np.sum(counts > 2)),
        "volume": float(mesh.volume),
        "area": float(mesh.area),
        "face_count": int(len(faces)),
        "vertex_count": int(len(vertices)),
    }


def components_overlap(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray) -> bool | None:
    """Whether closed components (``labels`` [F]: component of each face) share volume: the volume of their union
    (manifold3d) is below the sum of their volumes by more than 10⁻⁶ of it. ``None`` when a component is not a
    closed manifold (no volume to compare)."""
    import manifold3d as m3d

    solids, total = [], 0.0
    for k in range(int(labels.max()) + 1):
        sub = faces[labels == k]
        used, local = np.unique(sub, return_inverse=True)
        tri = local.reshape(-1, 3).astype(np.uint32)
        verts = np.asarray(vertices[used], dtype=np.float32)
        solid = m3d.Manifold(m3d.Mesh(vert_properties=verts, tri_verts=tri))
        if solid.status() != m3d.Error.NoError:
            return None
        if solid.volume() < 0:  # an inside-out component: the union needs outward faces
            solid = m3d.Manifold(m3d.Mesh(vert_properties=verts, tri_verts=np.ascontiguousarray(tri[:, ::-1])))
        solids.append(solid)
        total += abs(solid.volume())
    union = m3d.Manifold.batch_boolean(solids, m3d.OpType.Add).volume()
    return bool(union < total * (1.0 - 1e-6))


def part_axes(asset: ObjectAsset) -> tuple[np.ndarray, np.ndarray]:
    """Object axes of a labelled asset in its canonical frame, each a unit vector shape [3].

    GF: area-weighted centroid of the GRASP faces → area-weighted centroid of the FUNCTIONAL faces.
    FA: area-weighted mean inward normal (−n) of the FUNCTIONAL faces, i.e. the direction the finger pushes.
    """
    if asset.face_labels is None:
        raise AssetError(f"{asset.name}: face_labels is None; label the asset (affordance stage) before part_axes")
    areas, normals, centroids = face_areas_normals(asset.vertices, asset.faces)
    func = asset.face_labels == PartLabel.FUNCTIONAL
    grasp = asset.face_labels == PartLabel.GRASP
    if not func.any() or not grasp.any():
        raise AssetError(f"{asset.name}: needs both FUNCTIONAL and GRASP faces for part_axes")
    c_func = np.average(centroids[func], axis=0, weights=areas[func])
    c_grasp = np.average(centroids[grasp], axis=0, weights=areas[grasp])
    gf = c_func - c_grasp
    fa = -np.sum(normals[func] * areas[func, None], axis=0)
    for name, vec in (("GF", gf), ("FA", fa)):
        if np.linalg.norm(vec) < 1e-12:
            raise AssetError(f"{asset.name}: {name} axis is undefined (zero length); check the part labels")
    return gf / np.linalg.norm(gf), fa / np.linalg.norm(fa)
