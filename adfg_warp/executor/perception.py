"""Perception: fuse camera views, segment the object from the table, and estimate its 6-D pose by point-to-plane
ICP against the object model (closest points and face normals from Warp mesh queries), multi-start so that
near-symmetric objects land on the right side of their symmetry.

ICP estimates ``T`` (model → world). Each iteration moves the scene points into the model frame, ``x = T⁻¹ p``,
finds their closest model points ``c`` with normals ``n`` (one kernel over every start × point), and solves the
Gauss-Newton step of ``Σ (n·(x − c))²`` over a small twist ``(ω, v)``: residual rows ``r = n·(x − c)``, Jacobian
rows ``[x × n, n]``; correspondences farther than a shrinking trim distance are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from adfg_warp.executor.supports import in_boxes
from adfg_warp.kernels.icp import icp_rows_kernel
from adfg_warp.rotations import matrix_from_axis_angle


@dataclass(frozen=True)
class IcpResult:
    """Outcome of :func:`icp`."""

    pose: np.ndarray
    """Model → world pose, 4×4."""
    fitness: float
    """Fraction of scene points within ``inlier_dist`` of the model at the final pose."""
    residual: float
    """RMS point-to-plane residual of those inliers [m]."""
    points: int
    """Scene points used."""
    starts: int
    """Initial poses tried."""


def segment_object(points: np.ndarray, table_height: float, *, margin: float = 0.004, supports=None) -> np.ndarray:
    """Points above the table top by more than ``margin`` [m] and outside every support box ``supports``
    (:mod:`~adfg_warp.executor.supports`), each grown by ``margin``."""
    boxes = list(supports or [])
    keep = points[:, 2] > table_height + margin
    if boxes:
        keep &= ~in_boxes(points, boxes, margin)
    return points[keep]


def voxel_downsample(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point per occupied voxel of side ``voxel`` [m] (the mean of its points), in voxel order."""
    if len(points) == 0:
        return points
    keys = np.floor(points / voxel).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse.reshape(-1), points)
    return sums / counts[:, None]


def _twist(xi: np.ndarray) -> np.ndarray:
    """4×4 exp of a twist (ω, v), rotation by Rodrigues, translation first order (small steps)."""
    T = np.eye(4)
    angle = float(np.linalg.norm(xi[:3]))
    if angle > 1e-12:
        T[:3, :3] = matrix_from_axis_angle(xi[:3] / angle, angle)
    T[:3, 3] = xi[3:]
    return T


def start_poses(centroid: np.ndarray, model_vertices: np.ndarray, yaw_count: int, up_rotations) -> np.ndarray:
    """Initial model → world poses: each ``up_rotations`` (model-frame rotations that bring a resting face down)
    × ``yaw_count`` yaws about world z, placed so the model's centre sits at the scene ``centroid``."""
    out = []
    for R_up in up_rotations:
        for k in range(yaw_count):
            R = matrix_from_axis_angle(np.array([0.0, 0.0, 1.0]), 2 * np.pi * k / yaw_count) @ R_up
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = centroid - R @ model_vertices.mean(axis=0)
            out.append(T)
    return np.stack(out)


def _iterate(mesh: wp.Mesh, P: wp.array, poses: np.ndarray, trims: np.ndarray, device: str,
             keep_best: int | None = None, keep_at: int = -1) -> np.ndarray:
    """Gauss-Newton point-to-plane steps of every pose, one per trim distance; after step ``keep_at`` only the
    ``keep_best`` lowest-cost poses go on."""
    N = P.shape[0]
    poses = poses.copy()
    for it, trim in enumerate(trims):
        r, J, dist = _rows(mesh, P, poses, trim, device)
        cost = np.empty(len(poses))
        for s in range(len(poses)):
            w = (dist[s] <= trim).astype(np.float64)
            A = (J[s] * w[:, None]).T @ J[s] + 1e-9 * np.eye(6)
            b = (J[s] * w[:, None]).T @ r[s]
            xi = -np.linalg.solve(A, b)
            poses[s] = np.linalg.inv(_twist(xi) @ np.linalg.inv(poses[s]))
            cost[s] = (np.sum(w * r[s] ** 2) + (N - w.sum()) * trim ** 2) / N
        if it == keep_at and keep_best is not None and len(poses) > keep_best:
            poses = poses[np.argsort(cost, kind="stable")[:keep_best]]
    return poses


def _score(mesh: wp.Mesh, P: wp.array, poses: np.ndarray, inlier: float, device: str):
    """(fitness, inlier RMS residual) per pose."""
    r, _, dist = _rows(mesh, P, poses, inlier * 4, device)
    inl = dist <= inlier
    rms = np.sqrt(np.where(inl, r ** 2, 0.0).sum(axis=1) / np.maximum(inl.sum(axis=1), 1))
    return inl.mean(axis=1), rms


def icp(mesh: wp.Mesh, points: np.ndarray, starts: np.ndarray, *, iterations: int = 30, trim_start: float = 0.03,
        trim_end: float = 0.004, inlier_dist: float = 0.003, keep_best: int = 4, device: str = "cpu") -> IcpResult:
    """Point-to-plane ICP of scene ``points [N, 3]`` (world) onto ``mesh`` (model frame) from every ``starts
    [S, 4, 4]`` at once; after a third of the iterations only the ``keep_best`` lowest-cost starts go on. The trim
    distance shrinks geometrically from ``trim_start`` to ``trim_end`` [m]. Returns the pose with the highest
    fitness (points within ``inlier_dist``), ties broken by the lower residual."""
    P = wp.array(np.asarray(points, np.float32), dtype=wp.vec3, device=device)
    trims = trim_start * (trim_end / trim_start) ** (np.arange(iterations) / max(1, iterations - 1))
    poses = _iterate(mesh, P, np.asarray(starts, np.float64), trims, device, keep_best, iterations // 3)
    fitness, rms = _score(mesh, P, poses, inlier_dist, device)
    best = int(np.lexsort((rms, -fitness))[0])
    return IcpResult(poses[best], float(fitness[best]), float(rms[best]), len(points), len(starts))


def rescore(mesh: wp.Mesh, points: np.ndarray, pose: np.ndarray, result: IcpResult, *, inlier_dist: float = 0.003,
            device: str = "cpu") -> IcpResult:
    """``result`` moved to ``pose`` with its fitness and residual measured there."""
    P = wp.array(np.asarray(points, np.float32), dtype=wp.vec3, device=device)
    fitness, rms = _score(mesh, P, np.asarray(pose, np.float64)[None], inlier_dist, device)
    return IcpResult(np.asarray(pose, np.float64), float(fitness[0]), float(rms[0]), result.points, result.starts)


def _rows(mesh: wp.Mesh, P: wp.array, poses: np.ndarray, max_dist: float, device: str):
    S, N = len(poses), P.shape[0]
    inv = np.linalg.inv(poses).astype(np.float32)
    M = wp.array(inv, dtype=wp.mat44, device=device)
    r = wp.zeros((S, N), dtype=float, device=device)
    J = wp.zeros((S, N), dtype=wp.spatial_vector, device=device)
    d = wp.zeros((S, N), dtype=float, device=device)
    wp.launch(icp_rows_kernel, dim=(S, N), inputs=[mesh.id, float(max_dist), P, M], outputs=[r, J, d], device=device)
    return r.numpy().astype(np.float64), J.numpy().astype(np.float64), d.numpy()


def resting_rotations(vertices: np.ndarray, faces: np.ndarray, count: int) -> list[np.ndarray]:
    """Up to ``count`` model-frame rotations that set the mesh on its most probable resting faces (trimesh's
    quasi-static stable poses of the convex hull), most probable first."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    with np.errstate(all="ignore"):  # degenerate hull facets give harmless NaN probabilities inside trimesh
        transforms, _ = trimesh.poses.compute_stable_poses(mesh, n_samples=1, threshold=0.0)
    return [np.asarray(T[:3, :3], np.float64) for T in transforms[:count]]


def pose_error(T_est: np.ndarray, T_true: np.ndarray) -> tuple[float, float]:
    """(translation error [m], rotation error [deg]) between two 4×4 poses."""
    dR = T_est[:3, :3].T @ T_true[:3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1.0, 1.0)))
    return float(np.linalg.norm(T_est[:3, 3] - T_true[:3, 3])), float(angle)
