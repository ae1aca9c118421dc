"""Rotational symmetry of object models: found where it is (the flashlights), not where it is not; grasps turned
about the axis kept where the surface is the same and refused where it is not; the flashlight's turn about its axis
recovered by render-and-compare where ICP leaves it wrong."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import warp as wp

from adfg_warp.executor import perception as pe
from adfg_warp.executor import symmetry as sy
from adfg_warp.executor.grasps import Candidates, hand_points
from adfg_warp.hands import layout
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.objects.generators import generate
from adfg_warp.rotations import matrix_from_axis_angle


def _mesh(v, f):
    return wp.Mesh(wp.array(np.asarray(v, np.float32), dtype=wp.vec3),
                   wp.array(np.asarray(f, np.int32).reshape(-1), dtype=int))


@pytest.mark.parametrize(("category", "seed", "order"), [("flashlight", 0, 8), ("flashlight", 1, 36),
                                                         ("stapler", 0, None), ("spray_bottle", 0, None),
                                                         ("lotion_bottle", 0, None), ("drill", 0, None)])
def test_symmetry_found_where_the_model_has_it(category, seed, order):
    a = generate(category, seed)
    sym = sy.find_symmetry(a.vertices, a.faces, _mesh(a.vertices, a.faces))
    if order is None:
        assert sym is None
        return
    assert sym is not None and sym.order == order
    long_axis = np.linalg.eigh(np.cov(a.vertices.T))[1][:, -1]  # the flashlight's body axis
    assert abs(float(sym.axis @ long_axis)) > 0.999
    T = sym.turn(2 * np.pi / order)
    assert np.allclose(T[:3, :3] @ sym.axis, sym.axis) and np.allclose(T @ np.append(sym.centre, 1), [*sym.centre, 1])


@pytest.fixture(scope="module")
def shadow():
    from adfg_warp.hands.model import HandModel
    from adfg_warp.hands.spec import load_hand_spec

    return HandModel.from_spec(load_hand_spec("shadow"))


def _touching(shadow, make_mesh):
    """A grasp row and an object (``make_mesh()``, a trimesh) moved so that its surface is 1 mm from the hand's
    nearest surface point."""
    q = layout.make_q(np.zeros((1, 3)), np.eye(3)[None], np.zeros((1, shadow.dof_count)))[0]
    pts, _ = hand_points(shadow, q[None], "cpu")
    pts = pts[0]
    m = make_mesh()
    lowest = pts[np.argmin(pts[:, 2])]
    m.apply_translation(lowest - [0.0, 0.0, m.bounds[1, 2] + 0.001])  # the object just below the hand
    v, f = np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)
    asset = ObjectAsset(name="test", category="flashlight", vertices=v, faces=f, face_labels=np.ones(len(f), np.int8))
    return Candidates(q[None], asset, np.array([-1]), "test"), _mesh(v, f)


def test_turned_grasps_kept_on_a_cylinder_refused_on_a_bar(shadow):
    cyl = lambda: trimesh.creation.cylinder(radius=0.03, height=0.3, sections=72,  # noqa: E731
                                            transform=trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    cand, mesh = _touching(shadow, cyl)
    centre = cand.asset.vertices.mean(axis=0)
    sym = sy.Symmetry(centre, np.array([0.0, 1.0, 0.0]), 36)
    out = sy.turned_candidates(cand, shadow, sym, mesh, turns=12)
    assert len(out.q) == 12 and out.origin[0] == (0, 0.0) and out.describe(1).startswith("candidate 1 (grasp 0")
    # value check of one turned grasp: its hand points are the original's turned about the axis
    k = [i for i, o in enumerate(out.origin) if o[1] == 90.0][0]
    T = sym.turn(np.pi / 2)
    p0, _ = hand_points(shadow, cand.q, "cpu")
    p1, _ = hand_points(shadow, out.q[k:k + 1], "cpu")
    np.testing.assert_allclose(p1[0], p0[0] @ T[:3, :3].T + T[:3, 3], atol=1e-5)
    # a square bar claimed round: quarter turns meet the same faces; every other turn puts the hand into a corner
    bar = lambda: trimesh.creation.box(extents=(0.06, 0.3, 0.06))  # noqa: E731
    cand, mesh = _touching(shadow, bar)
    out = sy.turned_candidates(cand, shadow, sy.Symmetry(cand.asset.vertices.mean(axis=0),
                                                         np.array([0.0, 1.0, 0.0]), 36), mesh, turns=12)
    assert sorted(o[1] for o in out.origin[1:]) == [90.0, 180.0, 270.0]


def test_roll_refinement_recovers_the_flashlight_turn(four_views):
    rng = np.random.default_rng(7)
    asset = generate("flashlight", 1)
    V, F = asset.vertices, asset.faces
    model = _mesh(V, F)
    sym = sy.find_symmetry(V, F, model)
    rest = pe.resting_rotations(V, F, 4)
    R = matrix_from_axis_angle(np.array([0.0, 0.0, 1.0]), 0.7) @ rest[0]
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [0.5, 0.0, -(V @ R.T)[:, 2].min()]
    frames = four_views(V, F, T, rng)
    obj = pe.voxel_downsample(np.concatenate([f.points for f in frames]), 0.003)
    wrong = T @ sym.turn(np.radians(60.0))  # the pose an ICP blind to the button may return
    pose, score, before = sy.refine_roll(wrong, frames, model, sym, obj)
    dt, dr = pe.pose_error(pose, T)
    assert dt < 0.003 and dr < 3.0, (dt, dr)
    assert score > before
