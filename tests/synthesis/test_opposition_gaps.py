"""Patch gaps of synthesized grasps (synthesis/opposition.py): the palm patch of a power option and the partner pad of
a pinch option, measured against an analytic box SDF."""

from __future__ import annotations

import numpy as np
import trimesh

from adfg_warp.hands.fk import HandFK
from adfg_warp.hands.layout import make_q
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.model import ObjectModel
from adfg_warp.synthesis.opposition import patch_gaps, power_grasps

HALF = np.array([0.05, 0.02, 0.06])
CENTRE = np.array([0.011, -0.0111 - 0.005 - HALF[1], 0.038])
"""A box whose +y face lies 5 mm in front of the Shadow palm face (y = −11.1 mm in the palm frame)."""


def test_palm_and_pinch_patch_gaps_match_the_box():
    import warp as wp

    hand = HandModel.from_spec(load_hand_spec("shadow"), "cpu")
    mesh = trimesh.creation.box(extents=2 * HALF)
    v, f = np.asarray(mesh.vertices) + CENTRE, np.asarray(mesh.faces, np.int64)
    objects = ObjectModel.build([ObjectAsset("box", "test", v, f, np.full(len(f), int(PartLabel.GRASP), np.int8))],
                                "cpu", point_count=64, sdf_res=16)
    options = np.array([0, 3])  # index (from the palm) and thumb_index (from the index pad)
    assert power_grasps(hand, options).tolist() == [True, False]
    q = make_q(np.zeros((2, 3)), np.repeat(np.eye(3)[None], 2, axis=0), np.zeros((2, hand.q_width - 9)))
    gaps = patch_gaps(hand, objects, np.zeros(2, np.int64), q, options)
    np.testing.assert_allclose(gaps[0], 0.005, atol=1e-5)
    fk = HandFK(hand, 2, requires_grad=False)
    fk.forward(wp.array(q.astype(np.float32), dtype=float, device="cpu"))
    points = fk.points("contact")[0].numpy()[1].astype(np.float64)
    d = np.abs(points - CENTRE) - HALF
    box = np.linalg.norm(np.maximum(d, 0), axis=1) + np.minimum(d.max(axis=1), 0)
    pad = hand.contact_link.numpy() == hand.gf_start_link.numpy()[3]
    assert pad.sum() == 2
    np.testing.assert_allclose(gaps[1], box[pad].min(), atol=1e-5)
    assert gaps[1] > gaps[0]
