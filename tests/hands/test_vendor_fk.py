"""Built-in hand kinematics agree with the vendor MuJoCo models (link frames within 1 mm, rotations within 1e-4)."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

mujoco = pytest.importorskip("mujoco")

from hands_helpers import SHARED_VENDOR, gym_hand_dir, mujoco_frames, random_q, shadow_gym_joint  # noqa: E402

from adfg_warp.hands import layout  # noqa: E402
from adfg_warp.hands.fk import link_q_to_numpy, link_transforms  # noqa: E402
from adfg_warp.hands.model import HandModel  # noqa: E402

CONFIGS = 24


def _ours(spec, q):
    model = HandModel.from_spec(spec, "cpu", point_count=64)
    return link_q_to_numpy(link_transforms(model, wp.array(q, device="cpu")))


def test_shadow_matches_gymnasium_robotics(shadow_spec):
    mj_model = mujoco.MjModel.from_xml_path(str(gym_hand_dir() / "reach.xml"))
    mj_data = mujoco.MjData(mj_model)
    q = random_q(shadow_spec, CONFIGS, seed=3, identity=True)
    pos, rot = _ours(shadow_spec, q)
    bodies = [f"robot0:{name}" for name in shadow_spec.link_names]
    worst_p = worst_r = 0.0
    for b in range(CONFIGS):
        qpos = {shadow_gym_joint(n): float(layout.joints(q[b])[i]) for i, n in enumerate(shadow_spec.dof_names)}
        ref_p, ref_r = mujoco_frames(mj_model, mj_data, qpos, bodies, "robot0:palm")
        worst_p = max(worst_p, float(np.abs(ref_p - pos[b]).max()))
        worst_r = max(worst_r, float(np.abs(ref_r - rot[b]).max()))
    assert worst_p < 1e-3, f"link positions differ by {worst_p * 1e3:.3f} mm"
    assert worst_r < 1e-4
    # the configurations really move the hand (not a vacuous comparison)
    assert np.ptp(pos[:, shadow_spec.link_names.index("ffdistal")], axis=0).max() > 0.02


ALLEGRO_XML = SHARED_VENDOR / "allegro_menagerie" / "right_hand.xml"


@pytest.mark.skipif(not ALLEGRO_XML.is_file(), reason="../shared/hands_vendor/allegro_menagerie not present")
def test_allegro_matches_menagerie(allegro_spec):
    mj_model = mujoco.MjModel.from_xml_path(str(ALLEGRO_XML))
    mj_data = mujoco.MjData(mj_model)
    q = random_q(allegro_spec, CONFIGS, seed=5, identity=True)
    pos, rot = _ours(allegro_spec, q)
    worst_p = worst_r = 0.0
    for b in range(CONFIGS):
        qpos = {n: float(layout.joints(q[b])[i]) for i, n in enumerate(allegro_spec.dof_names)}
        ref_p, ref_r = mujoco_frames(mj_model, mj_data, qpos, allegro_spec.link_names, "palm")
        worst_p = max(worst_p, float(np.abs(ref_p - pos[b]).max()))
        worst_r = max(worst_r, float(np.abs(ref_r - rot[b]).max()))
    assert worst_p < 1e-3, f"link positions differ by {worst_p * 1e3:.3f} mm"
    assert worst_r < 1e-4
