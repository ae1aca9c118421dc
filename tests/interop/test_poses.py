"""synthesis/poses.py: squeeze = the six-axis test's closing target, pregrasp = opened and backed off along the
approach direction until no object sample is inside the hand (the primitive-SDF kernel), deterministic."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from adfg_warp.kernels.enums import PrimType

from adfg_warp.config import load_stage_config
from adfg_warp.hands import layout
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.synthesis.poses import (
    BACK_OFFS,
    PREGRASP_OPEN,
    PREGRASP_TOLERANCE,
    approach_direction,
    grasp_poses,
    object_samples,
    six_axis_config,
)
from adfg_warp.usd.hand_arrays import hand_arrays_from_spec, hand_link_poses

UNIFORM = replace(six_axis_config(), squeeze="uniform", flex_extra=0.5)
"""The uniform closing these tests check the poses against (the default squeeze, contact, needs the object)."""


def test_squeeze_uses_the_validation_config():
    assert six_axis_config().squeeze == load_stage_config("validation")["six_axis"]["squeeze"]
    assert six_axis_config(overrides=["six_axis.squeeze=uniform"]).squeeze == "uniform"


def test_approach_direction_points_out_of_the_palm():
    shadow = approach_direction(load_hand_spec("shadow"))
    allegro = approach_direction(load_hand_spec("allegro"))
    assert np.linalg.norm(shadow) == pytest.approx(1.0) and shadow[1] < -0.8  # Shadow's pads face local −y
    assert allegro[0] > 0.8  # Allegro's face local +x


def _sphere(radius, count=1500):
    rng = np.random.default_rng(0)
    p = rng.normal(size=(count, 3))
    return radius * p / np.linalg.norm(p, axis=1, keepdims=True)


def test_poses_of_a_palm_on_a_sphere():
    spec = load_hand_spec("shadow")
    hand = hand_arrays_from_spec(spec)
    n = approach_direction(spec)
    joints = np.clip(0.2, hand.joint_lower, hand.joint_upper)
    palm = np.array([0.011, -0.0111, 0.038])  # a point of the palm's pad
    radius = 0.03
    # grasp 1: sphere touching the palm pad 1 mm deep; grasp 2: the hand sunk 20 mm into it
    q = np.stack([layout.make_q((-(palm + n * (radius - 0.001)))[None], np.eye(3)[None], joints[None])[0],
                  layout.make_q((-(palm + n * (radius - 0.02)))[None], np.eye(3)[None], joints[None])[0]])
    points = [_sphere(radius)] * 2
    poses = grasp_poses(spec, q, points, cfg=UNIFORM)
    sign = hand.flexion_dof
    np.testing.assert_allclose(layout.joints(poses.squeeze), np.clip(joints + 0.5 * sign, hand.joint_lower,
                                                                     hand.joint_upper)[None].repeat(2, 0), atol=1e-6)
    np.testing.assert_array_equal(poses.squeeze[:, :9], q[:, :9])
    np.testing.assert_allclose(layout.joints(poses.pregrasp), np.clip(joints - PREGRASP_OPEN * sign,
                                                                      hand.joint_lower, hand.joint_upper)[None]
                               .repeat(2, 0), atol=1e-6)
    assert set(poses.back_off.tolist()) <= set(BACK_OFFS)
    np.testing.assert_allclose(poses.pregrasp[:, :3], q[:, :3] - poses.back_off[:, None] * n, atol=1e-6)
    assert poses.back_off[1] > poses.back_off[0]  # deeper start, larger retreat
    assert (poses.penetration <= PREGRASP_TOLERANCE).all()
    # the chosen retreat is the smallest free one: one step less is not free (checked here with host FK)
    for b in range(2):
        k = BACK_OFFS.index(poses.back_off[b])
        if k == 0:
            continue
        links = hand_link_poses(hand, layout.joints(poses.pregrasp[b]))
        origin = q[b, :3] - BACK_OFFS[k - 1] * n
        assert _depth(hand, links, points[b] - origin) > PREGRASP_TOLERANCE
    again = grasp_poses(spec, q, points, cfg=UNIFORM)
    for x, y in zip(poses, again):
        np.testing.assert_array_equal(x, y)


def _depth(hand, links, points):
    """Deepest point inside any primitive (NumPy; the hand at the origin with identity rotation)."""
    from adfg_warp.hands.sampling import primitive_sdf
    from adfg_warp.rotations import quat_to_matrix, tf_mul

    kinds = {int(PrimType.SPHERE): "sphere", int(PrimType.CAPSULE): "capsule", int(PrimType.BOX): "box"}
    worst = 0.0
    for c in range(len(hand.prim_link)):
        X = tf_mul(links[int(hand.prim_link[c])], hand.prim_X_link[c])
        local = (points - X[:3]) @ quat_to_matrix(X[3:][None])[0]
        worst = max(worst, float(-primitive_sdf(kinds[int(hand.prim_type[c])], hand.prim_size[c], local).min()))
    return worst


def test_no_free_retreat_takes_the_largest_and_reports_it():
    spec = load_hand_spec("allegro")
    hand = hand_arrays_from_spec(spec)
    q = layout.make_q(np.zeros((1, 3)), np.eye(3)[None], np.clip(0.0, hand.joint_lower, hand.joint_upper)[None])
    cloud = np.random.default_rng(1).uniform(-0.15, 0.15, (4000, 3))  # object samples all around the hand
    poses = grasp_poses(spec, q, [cloud], cfg=UNIFORM)
    assert poses.back_off[0] == BACK_OFFS[-1] and poses.penetration[0] > 0.005


def test_object_samples_scale():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    p = object_samples(v, np.array([[0, 1, 2]]), 0.5, count=50)
    assert p.shape == (50, 3) and (p >= 0).all() and (p.sum(axis=1) <= 0.5 + 1e-9).all()
