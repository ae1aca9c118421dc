"""Helpers shared by the hands tests (imported as ``hands_helpers``; pytest puts this folder on sys.path)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from adfg_warp.hands import layout
from adfg_warp.hands.spec import HandSpec

SHARED_VENDOR = Path(__file__).resolve().parents[2].parent / "shared" / "hands_vendor"


def gym_hand_dir() -> Path:
    """Folder of the Shadow MJCF shipped by gymnasium-robotics (always installed for the tests)."""
    import gymnasium_robotics

    return Path(os.path.dirname(gymnasium_robotics.__file__)) / "envs" / "assets" / "hand"


def random_q(spec: HandSpec, count: int, seed: int, *, translation_scale: float = 0.1,
             identity: bool = False) -> np.ndarray:
    """``count`` random grasp parameters with joints uniform inside the limits (float32 [count, 9 + dof])."""
    rng = np.random.default_rng(seed)
    lower = np.array([spec.joint(n).lower for n in spec.dof_names])
    upper = np.array([spec.joint(n).upper for n in spec.dof_names])
    joints = rng.uniform(lower, upper, size=(count, len(lower)))
    rot = np.tile(np.eye(3), (count, 1, 1)) if identity else layout.random_rotations(count, seed=seed + 1)
    trans = np.zeros((count, 3)) if identity else rng.normal(scale=translation_scale, size=(count, 3))
    return layout.make_q(trans, rot, joints)


def reference_fk(spec: HandSpec, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Independent NumPy float64 FK straight from the spec: ``q [B, 9 + dof]`` → positions ``[B, L, 3]``,
    rotations ``[B, L, 3, 3]`` (recursion over joints, Rodrigues rotations, mimic couplings)."""
    from adfg_warp.rotations import quat_to_matrix

    q = np.asarray(q, dtype=np.float64)
    dof = {n: i for i, n in enumerate(spec.dof_names)}
    names = spec.link_names
    out_p = np.zeros((q.shape[0], len(names), 3))
    out_r = np.zeros((q.shape[0], len(names), 3, 3))
    for b in range(q.shape[0]):
        frames = {spec.root: (layout.translation(q[b]), layout.rot6d_to_matrix(layout.rotation6d(q[b])))}
        for joint in spec.joints:
            p, r = frames[joint.parent]
            p = p + r @ np.asarray(joint.xyz)
            r = r @ quat_to_matrix(joint.quat)
            if joint.movable:
                src = joint.mimic.joint if joint.mimic else joint.name
                angle = layout.joints(q[b])[dof[src]]
                if joint.mimic:
                    angle = joint.mimic.scale * angle + joint.mimic.offset
                axis = np.asarray(joint.axis)
                if joint.type == "revolute":
                    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
                    r = r @ (np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k)
                else:
                    p = p + r @ axis * angle
            frames[joint.child] = (p, r)
        for i, n in enumerate(names):
            out_p[b, i], out_r[b, i] = frames[n]
    return out_p, out_r


def mujoco_frames(mj_model, mj_data, qpos: dict[str, float], bodies: list[str], root: str):
    """Set named joint positions, run ``mj_kinematics`` and return body positions ``[N, 3]`` and rotations
    ``[N, 3, 3]`` expressed in the frame of body ``root``."""
    import mujoco

    mj_data.qpos[:] = mj_model.qpos0
    for name, value in qpos.items():
        mj_data.qpos[mj_model.jnt_qposadr[mj_model.joint(name).id]] = value
    mujoco.mj_kinematics(mj_model, mj_data)
    rid = mj_model.body(root).id
    p0, r0 = mj_data.xpos[rid].copy(), mj_data.xmat[rid].reshape(3, 3).copy()
    ids = [mj_model.body(b).id for b in bodies]
    pos = (mj_data.xpos[ids] - p0) @ r0
    rot = np.einsum("ji,njk->nik", r0, mj_data.xmat[ids].reshape(-1, 3, 3))
    return pos, rot


def shadow_gym_joint(name: str) -> str:
    """Our Shadow joint name (``FFJ1`` distal … ``FFJ4``) → the gymnasium-robotics name (``robot0:FFJ0`` …)."""
    return f"robot0:{name[:3]}{int(name[3:]) - 1}"
