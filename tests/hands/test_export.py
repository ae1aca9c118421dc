"""URDF/MJCF export: pytorch-kinematics, MuJoCo and Newton load the files back with the same link frames."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hands_helpers import mujoco_frames, random_q, reference_fk
from test_fk import _toy_spec

from adfg_warp.errors import HandSpecError
from adfg_warp.hands import layout
from adfg_warp.hands.export import export_hand, to_mjcf, to_urdf


def _all_joint_values(spec, q):
    """Angles of every movable joint (mimic joints derived) per grasp: list of dicts."""
    dof = {n: i for i, n in enumerate(spec.dof_names)}
    out = []
    for row in q:
        values = {}
        for j in spec.joints:
            if not j.movable:
                continue
            if j.mimic is None:
                values[j.name] = float(layout.joints(row)[dof[j.name]])
            else:
                values[j.name] = j.mimic.scale * float(layout.joints(row)[dof[j.mimic.joint]]) + j.mimic.offset
        out.append(values)
    return out


@pytest.fixture(params=["shadow", "allegro", "toy"])
def spec(request, shadow_spec, allegro_spec):
    return {"shadow": shadow_spec, "allegro": allegro_spec, "toy": _toy_spec()}[request.param]


def test_urdf_loads_in_pytorch_kinematics(spec):
    pk = pytest.importorskip("pytorch_kinematics")
    chain = pk.build_chain_from_urdf(to_urdf(spec).encode())
    q = random_q(spec, 5, seed=51, identity=True)
    names = chain.get_joint_parameter_names()
    values = _all_joint_values(spec, q)
    th = torch.tensor([[v[n] for n in names] for v in values], dtype=torch.float64)
    frames = chain.to(dtype=torch.float64).forward_kinematics(th)
    ref_p, ref_r = reference_fk(spec, q)
    for i, link in enumerate(spec.link_names):
        m = frames[link].get_matrix().numpy()
        np.testing.assert_allclose(m[:, :3, 3], ref_p[:, i], atol=1e-6)
        np.testing.assert_allclose(m[:, :3, :3], ref_r[:, i], atol=1e-6)


def test_mjcf_loads_in_mujoco(spec):
    mujoco = pytest.importorskip("mujoco")
    mj_model = mujoco.MjModel.from_xml_string(to_mjcf(spec, free_root=True))
    assert mj_model.ngeom == sum(len(link.collision) for link in spec.links)
    mj_data = mujoco.MjData(mj_model)
    q = random_q(spec, 5, seed=52, identity=True)
    ref_p, ref_r = reference_fk(spec, q)
    for b, values in enumerate(_all_joint_values(spec, q)):
        pos, rot = mujoco_frames(mj_model, mj_data, values, spec.link_names, spec.root)
        np.testing.assert_allclose(pos, ref_p[b], atol=1e-6)
        np.testing.assert_allclose(rot, ref_r[b], atol=1e-6)
    if any(j.mimic for j in spec.joints):
        assert mj_model.neq == sum(1 for j in spec.joints if j.mimic)


def test_newton_loads_exports_with_same_fk(tmp_path, shadow_spec):
    newton = pytest.importorskip("newton")
    import warp as wp

    q = random_q(shadow_spec, 1, seed=53, identity=True)
    ref_p, ref_r = reference_fk(shadow_spec, q)
    for suffix in ("urdf", "xml"):
        path = export_hand(shadow_spec, tmp_path / f"shadow.{suffix}")
        builder = newton.ModelBuilder()
        (builder.add_urdf if suffix == "urdf" else builder.add_mjcf)(str(path), floating=False)
        model = builder.finalize(device="cpu")
        body_names = [str(k).split("/")[-1] for k in builder.body_label]
        joint_names = [str(k).split("/")[-1] for k in builder.joint_label]
        joint_q = model.joint_q.numpy()
        starts = model.joint_q_start.numpy()
        for i, name in enumerate(shadow_spec.dof_names):
            joint_q[starts[joint_names.index(name)]] = layout.joints(q[0])[i]
        state = model.state()
        newton.eval_fk(model, wp.array(joint_q, dtype=float, device="cpu"), model.joint_qd, state)
        body_q = state.body_q.numpy()
        for i, link in enumerate(shadow_spec.link_names):
            np.testing.assert_allclose(body_q[body_names.index(link), :3], ref_p[0, i], atol=1e-5,
                                       err_msg=f"{suffix} {link}")


def test_export_rejects_unknown_format(tmp_path, shadow_spec):
    with pytest.raises(HandSpecError, match="export format 'stl' unknown"):
        export_hand(shadow_spec, tmp_path / "a.urdf", "stl")
