"""The simulated depth camera: pinhole intrinsics, look-at extrinsics, one ray per pixel cast against the scene's
Warp mesh (``wp.mesh_query_ray``: the first hit only, so only the visible surface), then depth noise and missing
returns (random dropout and grazing incidence), back-projected to a world-frame point cloud.

Camera frame: OpenCV (x right, y down, z forward). ``extrinsics`` is the camera-to-world 4×4 pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from adfg_warp.kernels.raycast import raycast_depth_kernel


@dataclass(frozen=True)
class CameraModel:
    """A pinhole depth camera and its noise model."""

    width: int = 160
    height: int = 120
    fov_deg: float = 60.0
    """Horizontal field of view [deg]."""
    max_range: float = 2.0
    """Farthest return [m]."""
    depth_noise: float = 0.0005
    """Depth noise standard deviation [m] (Gaussian, on the depth along the optical axis)."""
    dropout: float = 0.02
    """Fraction of pixels with no return."""
    min_cos: float = 0.15
    """No return where the ray meets the surface at a cosine below this (grazing incidence)."""

    @property
    def intrinsics(self) -> np.ndarray:
        """3×3 pinhole matrix K."""
        f = 0.5 * self.width / np.tan(0.5 * np.deg2rad(self.fov_deg))
        return np.array([[f, 0.0, 0.5 * self.width], [0.0, f, 0.5 * self.height], [0.0, 0.0, 1.0]])


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera-to-world pose (OpenCV axes) of a camera at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(x, np.float64) for x in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z], axis=1)
    T[:3, 3] = eye
    return T


def raycast(mesh: wp.Mesh, camera: CameraModel, extrinsics: np.ndarray, device: str = "cpu"):
    """Noise-free ``(depth [H, W], cos [H, W], face [H, W])`` of one view of ``mesh`` (world frame)."""
    K = camera.intrinsics
    n = camera.width * camera.height
    depth = wp.zeros(n, dtype=float, device=device)
    cos = wp.zeros(n, dtype=float, device=device)
    face = wp.zeros(n, dtype=int, device=device)
    wp.launch(raycast_depth_kernel, dim=n, device=device,
              inputs=[mesh.id, wp.vec3(*extrinsics[:3, 3]), wp.mat33(*extrinsics[:3, :3].reshape(-1)),
                      float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]), camera.width,
                      camera.max_range],
              outputs=[depth, cos, face])
    shape = (camera.height, camera.width)
    return depth.numpy().reshape(shape), cos.numpy().reshape(shape), face.numpy().reshape(shape)


def depth_to_points(depth: np.ndarray, K: np.ndarray, extrinsics: np.ndarray) -> np.ndarray:
    """World-frame points [N, 3] of the pixels with a return (depth > 0), row-major pixel order."""
    v, u = np.nonzero(depth > 0)
    z = depth[v, u]
    x = (u + 0.5 - K[0, 2]) / K[0, 0] * z
    y = (v + 0.5 - K[1, 2]) / K[1, 1] * z
    cam = np.stack([x, y, z], axis=1)
    return cam @ extrinsics[:3, :3].T + extrinsics[:3, 3]


def capture_view(mesh: wp.Mesh, camera: CameraModel, extrinsics: np.ndarray, rng: np.random.Generator,
                 device: str = "cpu") -> tuple[np.ndarray, np.ndarray]:
    """One noisy view: ``(depth [H, W] with 0 for missing returns, points [N, 3] world frame)``."""
    depth, cos, _ = raycast(mesh, camera, extrinsics, device)
    hit = depth > 0
    noise = rng.normal(0.0, camera.depth_noise, depth.shape)
    drop = rng.random(depth.shape) < camera.dropout
    keep = hit & ~drop & (cos >= camera.min_cos)
    noisy = np.where(keep, depth + noise, 0.0)
    return noisy, depth_to_points(noisy, camera.intrinsics, extrinsics)
