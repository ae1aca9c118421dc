"""ICP recovers random resting poses of the five categories from 4 noisy depth views within 3 mm / 3°."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from adfg_warp.executor import perception as pe
from adfg_warp.executor.camera import CameraModel, capture_view, look_at
from adfg_warp.objects.generators import generate
from adfg_warp.objects.scales import scale_sizes
from adfg_warp.rotations import matrix_from_axis_angle

CATEGORIES = ("drill", "flashlight", "stapler", "spray_bottle", "lotion_bottle")


def _mesh(v, f):
    return wp.Mesh(wp.array(np.asarray(v, np.float32), dtype=wp.vec3),
                   wp.array(np.asarray(f, np.int32).reshape(-1), dtype=int))


@pytest.mark.parametrize("category", CATEGORIES)
def test_icp_recovers_random_pose_from_four_noisy_views(category):
    rng = np.random.default_rng(100 + CATEGORIES.index(category))
    asset = generate(category, 1).scaled(float(scale_sizes(category, 3)[int(rng.integers(3))]))
    V, F = asset.vertices, asset.faces
    rest = pe.resting_rotations(V, F, 4)
    R = matrix_from_axis_angle(np.array([0.0, 0.0, 1.0]), rng.uniform(0, 2 * np.pi)) @ rest[int(rng.integers(3))]
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), -(V @ R.T)[:, 2].min()]
    Vw = V @ R.T + T[:3, 3]
    table = np.array([[-1, -1, 0], [2, -1, 0], [2, 1, 0], [-1, 1, 0]], float)
    scene = _mesh(np.concatenate([Vw, table]), np.concatenate([F, len(Vw) + np.array([[0, 1, 2], [0, 2, 3]])]))
    cam = CameraModel()  # 0.5 mm depth noise, 2 % dropout, grazing returns dropped
    clouds = []
    for k in range(4):
        a = 2 * np.pi * k / 4 + 0.3
        E = look_at(T[:3, 3] + [0.45 * np.cos(a), 0.45 * np.sin(a), 0.35], T[:3, 3])
        _, pts = capture_view(scene, cam, E, rng)
        clouds.append(pts)
    obj = pe.voxel_downsample(pe.segment_object(np.concatenate(clouds), 0.0), 0.003)
    res = pe.icp(_mesh(V, F), obj, pe.start_poses(obj.mean(axis=0), V, 12, rest))
    dt, dr = pe.pose_error(res.pose, T)
    if category == "flashlight":
        # A body of revolution whose only asymmetry is a 3-7 mm button, unresolved at this camera resolution: its
        # turn about the body axis is not recovered (docs/executor.md); the axis itself and the position are.
        axis = np.linalg.eigh(np.cov(V.T))[1][:, -1]
        dr = float(np.degrees(np.arccos(min(1.0, abs(float((res.pose[:3, :3] @ axis) @ (R @ axis)))))))
    assert dt < 0.003 and dr < 3.0, (dt, dr)
    assert res.fitness > 0.9 and res.residual < 0.002
