"""Supports: two posts (and V-blocks) fitted under a box's and a lying cylinder's ends with the centre of mass between
them, the object staying on them under gravity (Newton), the support check refusing a hand in either post, the
segmentation removing both posts' points, and a one-post log replaying with its post."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adfg_warp.executor import supports as sp

BAND, SHARE, LOWER = 0.005, 0.5, 0.004


def _mesh(kind):
    import trimesh

    if kind == "box":  # 12 × 3 × 2 cm, lying on its 12 × 3 cm face
        m = trimesh.creation.box(extents=(0.12, 0.03, 0.02))
    else:  # r = 1.5 cm, 12 cm long, lying on its side (axis along x)
        m = trimesh.creation.cylinder(radius=0.015, height=0.12, sections=32)
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64), np.asarray(m.center_mass)


def _stand(kind, support="two_posts"):
    """(vertices, faces, centre of mass, boxes) in the frame of the mesh's most probable resting pose (its lowest
    point at 0)."""
    from adfg_warp.executor.perception import resting_rotations

    V, F, com = _mesh(kind)
    R = resting_rotations(V, F, 1)
    (boxes,) = sp.stands(support, V, F, com, R, 0.006, band=BAND, share=SHARE, lower=LOWER)
    V, com = V @ R[0].T, R[0] @ com
    lift = np.array([0.0, 0.0, V[:, 2].min()])
    return V - lift, F, com - lift, boxes


@pytest.mark.parametrize("kind", ["box", "cylinder"])
def test_two_posts_under_the_ends_centre_of_mass_between(kind):
    V, F, com, boxes = _stand(kind)
    assert len(boxes) == 2  # not the single-post fallback
    (xa, ya, ta, hu, hv, yaw_a), (xb, yb, tb, _, _, yaw_b) = sorted(boxes)
    assert np.cos(yaw_a) ** 2 == pytest.approx(1.0) and yaw_a == yaw_b  # along the long axis (x)
    # each post wholly under one end of the underside (x from -6 to 6 cm), at its end
    assert xa - hu == pytest.approx(-0.06, abs=1e-3) and xb + hu == pytest.approx(0.06, abs=1e-3)
    assert xa < com[0] < xb and abs(ya - com[1]) < hv and abs(yb - com[1]) < hv
    # each post's top is where the object's surface is lowest over it: it touches the object
    assert ta == pytest.approx(0.0, abs=1e-4) and tb == pytest.approx(0.0, abs=1e-4)
    assert sp.stable(sp.surface_points(V, F), boxes, com)
    assert not sp.stable(sp.surface_points(V, F), boxes[:1], com)  # one end alone does not hold it


def test_vblock_walls_touch_the_lying_cylinder_above_its_lowest_line():
    V, F, com, boxes = _stand("cylinder", "vblock")
    assert len(boxes) == 6  # per end: the groove bottom and two walls
    walls = [b for b in boxes if b[4] == LOWER and abs(b[1] - com[1]) > 0.005]
    assert len(walls) == 4
    for _, y, top, *_ in walls:  # a wall's top on the cylinder's surface over its inner edge
        inner = abs(y - com[1]) - LOWER
        assert top == pytest.approx(0.015 - np.sqrt(0.015**2 - inner**2), abs=1e-3)


def _settle(V, F, com, boxes, steps=250):
    """The object on ``boxes`` (world) under gravity, the hand away: its displacement [m] and turn [deg] after
    ``steps`` × 2 ms."""
    import newton
    import warp as wp

    builder = newton.ModelBuilder(gravity=(0.0, 0.0, -9.81))
    newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
    builder.default_shape_cfg.mu = 1.0
    builder.default_shape_cfg.gap = 0.002
    builder.add_shape_plane(body=-1, width=0.0, length=0.0)  # the table at z = 0
    for x, y, top, hu, hv, yaw in boxes:
        builder.add_shape_box(-1, xform=wp.transform((x, y, 0.5 * top), wp.quat_rpy(0.0, 0.0, yaw)), hx=hu, hy=hv,
                              hz=0.5 * top)
    body = builder.add_body(xform=wp.transform(tuple(com), wp.quat_identity()))
    builder.add_shape_mesh(body, mesh=newton.Mesh(V - com, F.reshape(-1)))
    model = builder.finalize("cpu")
    solver = newton.solvers.SolverMuJoCo(model, use_mujoco_contacts=False, njmax=400, nconmax=200)
    pipeline = newton.CollisionPipeline(model, deterministic=True)
    contacts = pipeline.contacts()
    s0, s1, control = model.state(), model.state(), model.control()
    for _ in range(steps):
        pipeline.collide(s0, contacts)
        solver.step(s0, s1, control, contacts, 0.002)
        s0, s1 = s1, s0
    q = s0.body_q.numpy()[body]
    return float(np.linalg.norm(q[:3] - com)), float(np.degrees(2 * np.arccos(min(1.0, abs(q[6])))))


@pytest.mark.parametrize("kind", ["box", "cylinder"])
def test_object_stays_on_its_two_posts_under_gravity(kind):
    V, F, com, boxes = _stand(kind)
    up = np.array([0.0, 0.0, 0.12])  # the stand's top at 12 cm
    boxes = sp.place(boxes, 0.0, up)
    moved, turned = _settle(V + up, F, com + up, boxes)
    assert moved < 1e-3 and turned < 1.0
    moved, _ = _settle(V + up, F, com + up, boxes[:1])  # the control: on one end post it falls off
    assert moved > 0.02


def _hand_check(boxes):
    """``Executor``'s support check for one grasp row of the Shadow hand at the world origin, against ``boxes``:
    (the row, its hand points, clear of the table, clear of the supports)."""
    from types import SimpleNamespace

    from adfg_warp.executor.grasps import hand_points
    from adfg_warp.executor.pipeline import Executor
    from adfg_warp.hands import layout
    from adfg_warp.hands.model import HandModel
    from adfg_warp.hands.spec import load_hand_spec

    hm = HandModel.from_spec(load_hand_spec("shadow"), "cpu")
    q = layout.make_q(np.array([[0.0, 0.0, 0.3]]), np.eye(3)[None], np.zeros((1, hm.dof_count))).astype(np.float32)
    pts = hand_points(hm, q, "cpu")[0][0]
    ex = SimpleNamespace(hand_model=hm, device="cpu", p={"table_clearance": 0.005},
                         driver=SimpleNamespace(table_height=0.0, supports=boxes))
    table, clear = Executor._clear_of_support(ex, q, np.eye(4))
    return pts, bool(table[0]), bool(clear[0])


def test_support_check_refuses_a_hand_in_either_post():
    pts, _, _ = _hand_check([])
    low = pts[np.argmin(pts[:, 2])]  # the hand's lowest point
    under = (float(low[0]), float(low[1]), float(low[2]) + 0.002, 0.004, 0.004, 0.3)  # a post up to just above it
    away = (float(low[0]) + 0.3, float(low[1]), float(low[2]) + 0.002, 0.004, 0.004, 0.0)
    assert _hand_check([away])[1:] == (True, True)
    assert _hand_check([under, away])[2] is False and _hand_check([away, under])[2] is False
    below = (float(low[0]), float(low[1]), float(low[2]) - 0.004, 0.004, 0.004, 0.0)  # 4 mm under it: within 5 mm
    assert _hand_check([away, below])[2] is False
    below = below[:2] + (float(low[2]) - 0.006,) + below[3:]  # 6 mm under it: clear
    assert _hand_check([away, below])[2] is True


def test_segmentation_removes_both_posts_points():
    import trimesh

    from adfg_warp.executor.perception import segment_object

    V, F, com, boxes = _stand("box")
    up = np.array([0.5, 0.0, 0.12])
    boxes = sp.place(boxes, 0.7, up)
    bv, bf = sp.box_mesh(boxes, 0.0)
    posts, _ = trimesh.sample.sample_surface(trimesh.Trimesh(bv, bf, process=False), 3000, seed=1)
    obj = V[:, :] + up + [0.0, 0.0, 0.005]  # the object's corners, above the posts' tops by more than the margin
    cloud = np.concatenate([posts, obj])
    kept = segment_object(cloud, 0.0, margin=0.004, supports=boxes)
    np.testing.assert_array_equal(kept, obj)
    assert len(segment_object(cloud, 0.0, margin=0.004, supports=boxes[:1])) > len(obj)  # the other post's stay


def _old_log(path, trials=2, supports=None):
    """A log as ``execute`` wrote it before support boxes: its one post in the ``run`` metadata only, one capture per
    trial; with ``supports``: each trial's boxes on ``/supports`` as today's logs have them."""
    from adfg_warp.executor.mcap_log import RunLog, point_cloud_msg, stamp

    log = RunLog(path)
    log.metadata("run", {"table_height": 0.0, "pedestal": [0.5, 0.0, 0.12, 0.008],
                         "arm_limits": {"lower": [-1.0] * 6, "upper": [1.0] * 6, "velocity": [1.0] * 6,
                                        "names": [f"j{k}" for k in range(6)]},
                         "hand_lower": [0.0], "hand_upper": [1.0]})
    rng = np.random.default_rng(0)
    for k in range(trials):
        log.log(float(k), "info", f"trial {k}: perceive")
        if supports is not None:
            log.write("/supports", "adfg_warp.Supports", float(k), {"timestamp": stamp(k), "trial": k,
                                                                    "boxes": supports[k]})
        pts = np.concatenate([rng.uniform([0.49, -0.01, 0.0], [0.51, 0.01, 0.12], (200, 3)),  # the post
                              rng.uniform([0.45, -0.05, 0.13], [0.55, 0.05, 0.2], (300, 3))])  # the object
        log.write("/camera/view0/points", "foxglove.PointCloud", k + 0.5, point_cloud_msg(k + 0.5, pts))
    log.close()


def test_a_one_post_log_replays_with_its_post(tmp_path):
    from adfg_warp.executor.perception import segment_object
    from adfg_warp.executor.replay_driver import ReplayDriver

    _old_log(tmp_path / "old.mcap")
    drv = ReplayDriver(tmp_path / "old.mcap")
    for k in range(2):
        drv.begin_trial(k)
        assert sp.boxes_of(drv) == [(0.5, 0.0, 0.12, 0.008, 0.008, 0.0)]
        cloud = drv.capture()[0].points.astype(np.float64)
        kept = segment_object(cloud, drv.table_height, margin=0.004, supports=sp.boxes_of(drv))
        assert len(kept) == 300 and np.all(kept[:, 2] > 0.124)
    # a driver written before support boxes (only `pedestal`) reads as its post
    assert json.loads(json.dumps(sp.boxes_of(type("Old", (), {"pedestal": (0.5, 0.0, 0.12, 0.008)})())))[0][3] == 0.008
    boxes = [[[0.45, 0.0, 0.12, 0.006, 0.005, 0.1], [0.55, 0.0, 0.121, 0.006, 0.005, 0.1]],
             [[0.5, 0.02, 0.12, 0.006, 0.006, 0.0]]]
    _old_log(tmp_path / "new.mcap", supports=boxes)  # each trial's logged boxes come back in that trial
    drv = ReplayDriver(tmp_path / "new.mcap")
    for k in (1, 0):
        drv.begin_trial(k)
        assert sp.boxes_of(drv) == [tuple(b) for b in boxes[k]]
