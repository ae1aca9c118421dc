"""The release step (adfg_warp/synthesis/release.py): a fingertip and the palm pushed 2 mm into a flat patch come out
to the target and no further, a grasp already clear is untouched bit for bit, the same bits every run, and the option
off leaves the recorded config (so the plan hash) as it was. Option off = bit-identical records is
tests/test_reference.py."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp
from adfg_warp.kernels.enums import PrimType

from adfg_warp.config import load_stage_config
from adfg_warp.hands import layout
from adfg_warp.hands.fk import link_transforms
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.rotations import quat_to_matrix
from adfg_warp.synthesis.init import pregrasp_joints
from adfg_warp.synthesis.pipeline import dataset_config
from adfg_warp.synthesis.release import first_within, near_samples, primitive_depths, reach, release

DEPTH = 0.002
"""How far the patch cuts into the primitive [m]."""


@pytest.fixture(scope="module")
def shadow():
    return load_hand_spec("shadow")


def _setup(spec, device, link: str):
    model = HandModel.from_spec(spec, device, point_count=1)
    q = layout.make_q(np.zeros((1, 3)), np.eye(3)[None], pregrasp_joints(model, 0.3)[None])
    X = link_transforms(model, wp.array(q, dtype=float, device=device)).numpy()[0]
    prim = int(np.flatnonzero(model.prim_link.numpy() == model.link_names.index(link))[0])
    return model, q, X[model.link_names.index(link)], prim


def _patch(X_link: np.ndarray, model: HandModel, prim: int, depth: float, half: float = 0.008):
    """A 1 mm grid of object samples on a plane cutting ``depth`` into primitive ``prim``'s −y side, outward normal
    +y of its link (towards the primitive), ``±half`` around the primitive centre: ([1, N, 3], [1, N, 3])."""
    R = quat_to_matrix(X_link[None, 3:])[0]
    Xp = model.prim_X_link.numpy()[prim]
    centre = X_link[:3] + R @ Xp[:3]
    size = model.prim_size.numpy()[prim]
    thickness = size[1] if int(model.prim_type.numpy()[prim]) == PrimType.BOX else size[0]  # half y / radius
    u, v = np.meshgrid(np.arange(-half, half + 1e-9, 0.001), np.arange(-half, half + 1e-9, 0.001))
    origin = centre - R[:, 1] * (thickness - depth)
    pts = origin + u.reshape(-1, 1) * R[:, 0] + v.reshape(-1, 1) * R[:, 2]
    return pts[None].astype(np.float32), np.repeat(R[:, 1][None, None], pts.shape[0], axis=1).astype(np.float32)


def _cfg(**changes):
    cfg = dict(load_stage_config("synth")["release"])
    cfg.update(changes)
    return cfg


def test_first_within_interpolates_and_falls_back():
    grid = np.array([0.0, 0.1, 0.2, 0.3])
    depth = np.array([[0.0, 1.0, 1.0, 1.0],      # within at once: no move
                      [3.0, 2.0, 0.0, 0.0],      # crosses 1 between 0.1 and 0.2: 0.1 + 0.5 * 0.1
                      [3.0, 2.5, 2.0, 2.2]])     # never within 1: the least deep trial
    np.testing.assert_allclose(first_within(depth, grid, 1.0), [0.0, 0.15, 0.2])


def test_release_opens_a_penetrating_finger_to_the_target(shadow, device):
    model, q, X, prim = _setup(shadow, device, "ffdistal")
    points, normals = _patch(X, model, prim, DEPTH)
    before, _ = primitive_depths(model, q, points)
    assert abs(before[0, prim] - DEPTH) < 2e-4 and before.max() == before[0, prim]
    cfg = _cfg(target=0.0005)
    out = release(model, shadow, q, points, normals, cfg)
    after, _ = primitive_depths(model, out, points)
    assert after.max() <= cfg["target"] + 5e-5  # linear interpolation between 0.02 rad trials
    assert after.max() > cfg["target"] - 3e-4  # stops near the target: still in contact
    changed = np.flatnonzero(out[0] != q[0])
    ff = [layout.JOINT_START + model.dof_names.index(n) for n in ("FFJ1", "FFJ2", "FFJ3")]
    assert len(changed) > 0 and set(changed) <= set(ff)  # only the index finger's flexion joints moved
    assert np.all(layout.joints(out)[0] <= layout.joints(q)[0] + 1e-7)  # they opened (Shadow flexes positive)
    again = release(model, shadow, q, points, normals, cfg)
    assert again.tobytes() == out.tobytes()


def test_release_backs_a_penetrating_palm_off(shadow, device):
    model, q, X, prim = _setup(shadow, device, "palm")
    points, normals = _patch(X, model, prim, DEPTH, half=0.01)
    before, _ = primitive_depths(model, q, points)
    assert before[0, prim] > DEPTH - 2e-4
    cfg = _cfg(target=0.0005)
    out = release(model, shadow, q, points, normals, cfg)
    after, _ = primitive_depths(model, out, points)
    assert after.max() <= cfg["target"] + 5e-5
    assert np.array_equal(layout.joints(out), layout.joints(q)) and np.array_equal(layout.rotation6d(out),
                                                                                  layout.rotation6d(q))
    step = layout.translation(out)[0] - layout.translation(q)[0]
    R = quat_to_matrix(X[None, 3:])[0]
    np.testing.assert_allclose(step / np.linalg.norm(step), R[:, 1], atol=1e-5)  # along the patch normal
    assert 0.001 < np.linalg.norm(step) < 0.002


def test_release_leaves_a_clear_grasp_bit_identical(shadow, device):
    model, q, X, prim = _setup(shadow, device, "ffdistal")
    points, normals = _patch(X, model, prim, -0.003)  # 3 mm short of the pad
    q2 = np.concatenate([q, q])
    out = release(model, shadow, q2, np.repeat(points, 2, axis=0), np.repeat(normals, 2, axis=0), _cfg())
    assert out.dtype == np.float32 and out.tobytes() == q2.astype(np.float32).tobytes()


def test_release_off_is_not_recorded():
    cfg = load_stage_config("synth")
    assert "release" not in dataset_config(cfg)
    on = {**cfg, "release": {**cfg["release"], "enabled": True}}
    assert dataset_config(on)["release"]["enabled"] is True


def test_near_samples_keep_the_samples_by_the_hand(shadow, device):
    model, q, X, prim = _setup(shadow, device, "ffdistal")
    points, normals = _patch(X, model, prim, DEPTH)
    N = points.shape[1]
    grasp_points = np.full((2, N + 1, 3), 0.5, np.float32)  # grasp 1: every sample 0.5 m off
    grasp_points[0, :N] = points[0]
    grasp_normals = np.zeros_like(grasp_points)
    grasp_normals[0, :N] = normals[0]
    p, n = near_samples(model, np.concatenate([q, q]), grasp_points, grasp_normals, 0.01)
    assert p.shape == (2, N, 3)  # the patch is all within 1 cm of the fingertip; the far samples are not
    assert np.array_equal(p[0], points[0]) and np.array_equal(n[0], normals[0])
    assert np.all(p[1] == 1.0e3)  # nothing near: one sample 1 km away (padded)


def test_reach_bounds_the_motion_of_the_primitives(shadow, device):
    model, q, X, prim = _setup(shadow, device, "ffdistal")
    trial = np.repeat(q[:, None], 3, axis=1)
    layout.translation(trial)[0] += np.array([[0.0, 0.0, 0.0], [0.003, 0.0, 0.0], [0.0, 0.004, 0.0]])
    np.testing.assert_allclose(reach(model, q, trial)[0], [0.0, 0.003, 0.004], atol=1e-6)  # a translation: exact
    layout.joints(trial)[0, 2, model.dof_names.index("FFJ3")] -= 0.1  # the index finger opens by 0.1 rad
    tip = reach(model, q, trial)[0, 2]
    assert 0.004 + 0.1 * 0.045 < tip < 0.004 + 0.1 * 0.1  # the distal capsule is 45–100 mm from FFJ3
