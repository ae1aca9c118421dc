"""Axis alignment: GF maps exactly, FA maps within the plane orthogonal to GF, results are rotations."""

import numpy as np

from adfg_warp.synthesis.align import align_rotation, axis_angle_matrix


def test_align_rotation_maps_axes():
    rng = np.random.default_rng(0)
    gf_h, fa_h, gf_o, fa_o = (rng.normal(size=(50, 3)) for _ in range(4))
    r = align_rotation(gf_h, fa_h, gf_o, fa_o)
    np.testing.assert_allclose(r @ np.swapaxes(r, -1, -2), np.broadcast_to(np.eye(3), r.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-9)
    unit = lambda v: v / np.linalg.norm(v, axis=-1, keepdims=True)  # noqa: E731
    np.testing.assert_allclose(np.einsum("bij,bj->bi", r, unit(gf_h)), unit(gf_o), atol=1e-9)
    # FA: the image of the hand FA, with its GF part removed, points along the object FA with its GF part removed.
    perp = lambda v, g: unit(v - (v * unit(g)).sum(-1, keepdims=True) * unit(g))  # noqa: E731
    np.testing.assert_allclose(np.einsum("bij,bj->bi", r, perp(fa_h, gf_h)), perp(fa_o, gf_o), atol=1e-9)


def test_degenerate_fa_still_gives_rotation():
    r = align_rotation(np.array([[0, 0, 1.0]]), np.array([[0, 0, 2.0]]), np.array([[1.0, 0, 0]]),
                       np.array([[0, 1.0, 0]]))
    np.testing.assert_allclose(r[0] @ [0, 0, 1.0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(r[0]), 1.0)


def test_axis_angle_matrix():
    r = axis_angle_matrix(np.array([[0, 0, 1.0]]), np.array([np.pi / 2]))
    np.testing.assert_allclose(r[0] @ [1.0, 0, 0], [0, 1, 0], atol=1e-12)


def test_fa_first_aligns_the_push_direction_exactly():
    """``init.fa_first``: the listed functional finger's grasps map the hand FA exactly onto the object FA (GF only
    in the plane orthogonal to it); the others keep GF exact. Jitter off, one roll, so R is the alignment itself."""
    import pytest

    from adfg_warp.errors import ConfigError
    from adfg_warp.hands.layout import rot6d_to_matrix
    from adfg_warp.hands.model import HandModel
    from adfg_warp.hands.spec import load_hand_spec
    from adfg_warp.objects.generators import generate
    from adfg_warp.synthesis.context import SynthContext
    from adfg_warp.synthesis.init import _hand_axes, initialize, pregrasp_joints
    from adfg_warp.synthesis.pipeline import load_synth_config

    spec = load_hand_spec("shadow")
    hand = HandModel.from_spec(spec, "cpu")
    still = ["init.jitter_rotation=0", "init.jitter_tilt=0", "init.jitter_translation=0", "init.roll_candidates=1"]
    asset = generate("drill", 0).scaled(0.2)  # the drill's functional finger is the index
    rot, gaps = {}, {}
    for first in ("[]", "[index]"):
        config = load_synth_config(None, still + [f"init.fa_first={first}"])
        ctx = SynthContext.build(hand, spec, [asset], config, "cpu")
        init = initialize(ctx, np.zeros(2, np.int64), np.arange(2), seed=0)
        axes = _hand_axes(ctx, pregrasp_joints(hand, float(config["init"]["axes_flex"])))
        r = rot6d_to_matrix(init.q0[:, 3:9].astype(np.float64))
        gf_h = axes.gf_end[init.option] - axes.gf_start[init.option]
        gf_h /= np.linalg.norm(gf_h, axis=1, keepdims=True)
        fa_h = axes.fa_normal[init.finger]
        gf_o, fa_o = ctx.object_gf[[0, 0]], ctx.object_fa[[0, 0]]
        rot[first] = r
        gaps[first] = (np.abs(np.einsum("bij,bj->bi", r, gf_h) - gf_o).max(),
                       np.abs(np.einsum("bij,bj->bi", r, fa_h) - fa_o).max())
    assert gaps["[]"][0] < 1e-5 and gaps["[]"][1] > 1e-2      # GF exact, FA only in its plane
    assert gaps["[index]"][1] < 1e-5 and gaps["[index]"][0] > 1e-2  # FA exact, GF only in its plane
    with pytest.raises(ConfigError, match="init.fa_first: 'pinky'"):
        initialize(SynthContext.build(hand, spec, [asset], load_synth_config(None, ["init.fa_first=[pinky]"]), "cpu"),
                   np.zeros(1, np.int64), np.arange(1), seed=0)
