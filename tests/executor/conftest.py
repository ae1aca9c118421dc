"""Shared set-up of the executor tests: an object posed on a table and seen by the four default depth cameras."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp


@pytest.fixture
def four_views():
    """``four_views(V, F, T, rng)``: the mesh ``(V, F)`` posed by ``T`` on a table top at z = 0, seen by four
    noisy default cameras around it 0.45 m away and 0.35 m up; one ``CameraFrame`` per view with the object's
    segmented points."""
    from adfg_warp.executor import perception as pe
    from adfg_warp.executor.camera import CameraModel, capture_view, look_at
    from adfg_warp.executor.driver import CameraFrame

    def make(V, F, T, rng):
        Vw = V @ T[:3, :3].T + T[:3, 3]
        table = np.array([[-1, -1, 0], [2, -1, 0], [2, 1, 0], [-1, 1, 0]], float)
        faces = np.concatenate([F, len(Vw) + np.array([[0, 1, 2], [0, 2, 3]])])
        scene = wp.Mesh(wp.array(np.concatenate([Vw, table]).astype(np.float32), dtype=wp.vec3),
                        wp.array(faces.astype(np.int32).reshape(-1), dtype=int))
        cam = CameraModel()  # 0.5 mm depth noise, 2 % dropout, grazing returns dropped
        frames = []
        for k in range(4):
            a = 2 * np.pi * k / 4 + 0.3
            E = look_at(T[:3, 3] + [0.45 * np.cos(a), 0.45 * np.sin(a), 0.35], T[:3, 3])
            _, pts = capture_view(scene, cam, E, rng)
            frames.append(CameraFrame(f"view{k}", pe.segment_object(pts, 0.0), cam.intrinsics, E, cam.width,
                                      cam.height))
        return frames

    return make
