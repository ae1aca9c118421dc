"""``dataset export --format dexgraspnet``: DexGraspNet's layout, joint names, static x-y-z Euler angles and scale
semantics; the ``interop:`` section's parsing and the frame conversion both ways."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from interop_data import make_dataset

from adfg_warp.cli import main
from adfg_warp.errors import HandSpecError
from adfg_warp.hands.layout import random_rotations
from adfg_warp.hands.spec import load_hand_spec, spec_from_dict, spec_to_dict
from adfg_warp.interop.frames import conversion, from_tool, to_tool
from adfg_warp.rotations import matrix_to_rpy, quat_to_matrix, rpy_to_matrix


def _rz_ry_rx(x, y, z):
    cx, sx, cy, sy, cz, sz = np.cos(x), np.sin(x), np.cos(y), np.sin(y), np.cos(z), np.sin(z)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


@pytest.mark.parametrize("hand", ["shadow", "allegro"])
def test_layout_names_euler_scale(tmp_path, hand):
    path, q, angles = make_dataset(tmp_path / "d.h5", hand)
    out = tmp_path / "dgn"
    assert main(["dataset", "export", str(path), str(out), "--format", "dexgraspnet", "--json"]) == 0
    records = {int(r["adfg"]["row"]): (name, r) for name in ("box_a", "box_b")
               for r in np.load(out / f"{name}.npy", allow_pickle=True)}
    assert sorted(records) == [0, 1, 2, 3]
    for row, (name, rec) in records.items():
        qpos = rec["qpos"]
        assert rec["scale"] == pytest.approx(0.8 if row % 2 == 0 else 1.2)
        r = _rz_ry_rx(qpos["WRJRx"], qpos["WRJRy"], qpos["WRJRz"])  # transforms3d.euler.euler2mat(x, y, z), sxyz
        np.testing.assert_allclose(r, quat_to_matrix(np.asarray(_quat(q[row]))[None])[0], atol=1e-5)
        np.testing.assert_allclose([qpos[k] for k in ("WRJTx", "WRJTy", "WRJTz")], q[row, :3], atol=1e-6)
        if hand == "shadow":  # DexGraspNet numbers Shadow's joints one lower: robot0:FFJ3 is our FFJ4
            assert qpos["robot0:FFJ3"] == pytest.approx(angles[row, 0]) and "robot0:FFJ4" not in qpos
            assert qpos["robot0:LFJ4"] == pytest.approx(angles[row, 12]) and qpos["robot0:THJ0"] == pytest.approx(
                angles[row, 21])
            assert len(qpos) == 6 + 22
        else:
            assert [qpos[f"joint_{i}.0"] for i in range(16)] == pytest.approx(angles[row].tolist())
        assert rec["adfg"]["validated"] == (row == 0) and rec["adfg"]["scale_index"] == row % 2
        mesh = trimesh.load(out / "meshdata" / name / "coacd" / "decomposed.obj", force="mesh", process=False)
        extent = (0.05, 0.03, 0.12) if name == "box_a" else (0.04, 0.04, 0.08)
        np.testing.assert_allclose(np.ptp(mesh.vertices, axis=0), extent, atol=1e-6)  # metres; × scale in the tool


def _quat(q_row):
    from adfg_warp.hands.layout import rot6d_to_matrix
    from adfg_warp.rotations import matrix_to_quat

    return matrix_to_quat(rot6d_to_matrix(np.asarray(q_row[3:9], np.float64)[None]))[0]


def test_euler_round_trip_and_gimbal():
    """DexGraspNet's WRJR angles are ``rotations.matrix_to_rpy`` (sxyz: R = Rz·Ry·Rx), checked against
    transforms3d's ``euler2mat`` convention written out: Rx, Ry, Rz composed by hand."""
    r = random_rotations(200, seed=5)
    np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(r)), r, atol=1e-9)
    x, y, z = 0.4, -0.5, 0.6
    rx = np.array([[1, 0, 0], [0, np.cos(x), -np.sin(x)], [0, np.sin(x), np.cos(x)]])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rz = np.array([[np.cos(z), -np.sin(z), 0], [np.sin(z), np.cos(z), 0], [0, 0, 1]])
    np.testing.assert_allclose(rpy_to_matrix([x, y, z]), rz @ ry @ rx, atol=1e-12)
    gimbal = rpy_to_matrix(np.array([[0.3, np.pi / 2, 0.0]]))
    np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(gimbal)), gimbal, atol=1e-6)


@pytest.mark.parametrize("hand,fmt", [("shadow", "dexgraspbench"), ("allegro", "dexgraspbench"),
                                      ("shadow", "dexgraspnet")])
def test_to_tool_and_back(hand, fmt):
    spec = load_hand_spec(hand)
    conv = conversion(spec, fmt)
    names = [j.name for j in spec.joints if j.movable]
    rng = np.random.default_rng(2)
    t, r, a = rng.normal(size=(5, 3)), random_rotations(5, seed=1), rng.normal(size=(5, len(names)))
    p, rt, j = to_tool(conv, names, t, r, a)
    back = from_tool(conv, names, p, rt, j)
    for x, y in zip(back, (t, r, a)):
        np.testing.assert_allclose(x, y, atol=1e-12)


def test_interop_section_errors_name_the_field():
    data = spec_to_dict(load_hand_spec("allegro"))
    data["interop"] = {"dexgraspbench": {"hand": "allegro", "joints": {"ffj0": "nope"}}}
    with pytest.raises(HandSpecError, match="interop.dexgraspbench.*unknown joint 'nope'"):
        spec_from_dict(data, source="t.yaml")
    data["interop"] = {"dexgraspbench": {"hand": "allegro", "joints": {"a": "ffj0", "b": "ffj0"}}}
    with pytest.raises(HandSpecError, match="mapped twice"):
        spec_from_dict(data, source="t.yaml")
    data["interop"] = {"dexgraspbench": {"hand": "allegro", "joints": {"a": "ffj0"}, "extra": 1}}
    with pytest.raises(HandSpecError, match="unknown key"):
        spec_from_dict(data, source="t.yaml")
    del data["interop"]  # no section: the hand's own frame and names
    conv = conversion(spec_from_dict(data), "dexgraspbench")
    assert conv.root_xyz == (0.0, 0.0, 0.0) and conv.joints[0] == ("ffj0", "ffj0") and not conv.flip
