"""The simulated arm: a 6-DoF chain with UR5e's published Denavit-Hartenberg parameters, capsule links, built as a
Newton articulation; its forward kinematics (``newton.eval_fk``) and inverse kinematics (``newton.ik``: position and
rotation objectives on the hand mount plus joint limits, Levenberg-Marquardt, several seeds).

Frame ``i`` follows frame ``i−1`` by ``Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)``. In Newton, joint ``i`` rotates body
``i`` about z at the constant part ``Tz(d_{i−1}) Tx(a_{i−1}) Rx(α_{i−1})`` of the link before it; the flange is body 6
after its own constant part, and the hand's wrist frame sits at ``flange · mount``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

UR5E_DH = {
    "d": (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996),
    "a": (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0),
    "alpha": (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0),
}
"""UR5e kinematics as Universal Robots publishes them [m, rad]."""
JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
JOINT_LIMIT = 2 * np.pi
"""Joint position limit [rad] (±, every joint of the UR5e)."""
VELOCITY_LIMIT = np.array([np.pi, np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi]) / 2
"""Joint speed limits [rad/s] (half of the UR5e's maximum)."""
HOME = np.array([0.0, -1.6, 1.6, -1.57, -1.57, 0.0])
"""A folded pose above the table, in front of the base."""


def _link_constant(i: int) -> np.ndarray:
    d, a, al = UR5E_DH["d"][i], UR5E_DH["a"][i], UR5E_DH["alpha"][i]
    T = np.eye(4)
    c, s = np.cos(al), np.sin(al)
    T[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
    T[:3, 3] = [a, 0.0, d]
    return T


def _transform(T: np.ndarray):
    from adfg_warp.rotations import matrix_to_quat

    q = matrix_to_quat(T[:3, :3])
    return wp.transform(wp.vec3(*T[:3, 3]), wp.quat(*q))


def dh_forward(q: np.ndarray, mount: np.ndarray | None = None) -> list[np.ndarray]:
    """Reference FK in NumPy: the 4×4 world poses of bodies 1..6 and the wrist (``flange · mount``)."""
    out, T = [], np.eye(4)
    for i in range(6):
        c, s = np.cos(q[i]), np.sin(q[i])
        Rz = np.eye(4)
        Rz[:2, :2] = [[c, -s], [s, c]]
        T = T @ Rz
        out.append(T.copy())
        T = T @ _link_constant(i)
    out.append(T @ (np.eye(4) if mount is None else mount))
    return out


@dataclass
class Arm:
    """The arm's Newton model, state and IK solver."""

    base: np.ndarray
    """Base pose in the world, 4×4."""
    mount: np.ndarray
    """Wrist (hand root) frame in the flange frame, 4×4."""
    device: str = "cpu"
    ik_seeds: int = 16
    ik_iterations: int = 40

    def __post_init__(self):
        import newton
        import newton.ik as ik

        b = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
        parent, X = -1, self.base
        radius = 0.045
        for i in range(6):
            body = b.add_link(xform=_transform(X), label=f"arm/{JOINT_NAMES[i]}")
            b.add_joint_revolute(parent, body, parent_xform=_transform(X if parent < 0 else _link_constant(i - 1)),
                                 child_xform=wp.transform_identity(), axis=(0.0, 0.0, 1.0),
                                 limit_lower=-JOINT_LIMIT, limit_upper=JOINT_LIMIT, label=f"arm/{JOINT_NAMES[i]}")
            C = _link_constant(i)
            length = float(np.linalg.norm(C[:3, 3]))
            if length > 1e-6:
                from adfg_warp.rotations import quat_between

                centre = wp.transform(wp.vec3(*(0.5 * C[:3, 3])), wp.quat(*quat_between([0, 0, 1.0], C[:3, 3])))
                b.add_shape_capsule(body, xform=centre, radius=radius, half_height=0.5 * length)
            parent = body
        b.add_articulation(list(range(6)))
        self.model = b.finalize(device=self.device)
        self.state = self.model.state()
        self.q = HOME.copy()
        flange_wrist = _link_constant(5) @ self.mount
        self._target_p = wp.zeros(1, dtype=wp.vec3, device=self.device)
        self._target_r = wp.zeros(1, dtype=wp.vec4, device=self.device)
        objectives = [
            ik.IKObjectivePosition(5, wp.vec3(*flange_wrist[:3, 3]), self._target_p),
            ik.IKObjectiveRotation(5, wp.quat(*_quat(flange_wrist)),
                                   self._target_r),
            ik.IKObjectiveJointLimit(self.model.joint_limit_lower, self.model.joint_limit_upper, weight=10.0),
        ]
        self.solver = ik.IKSolver(self.model, 1, objectives, optimizer=ik.IKOptimizer.LM,
                                  sampler=ik.IKSampler.GAUSS if self.ik_seeds > 1 else ik.IKSampler.NONE,
                                  n_seeds=self.ik_seeds, noise_std=0.4)
        self._q_in = wp.zeros((1, 6), dtype=wp.float32, device=self.device)
        self._q_out = wp.zeros((1, 6), dtype=wp.float32, device=self.device)

    def link_poses(self, q: np.ndarray | None = None) -> list[np.ndarray]:
        """World poses (4×4) of the six links and the wrist at ``q`` (default: the current joints), through
        ``newton.eval_fk``."""
        import newton

        q = self.q if q is None else q
        newton.eval_fk(self.model, wp.array(np.asarray(q, np.float32), device=self.device), self.model.joint_qd,
                       self.state)
        bq = self.state.body_q.numpy().astype(np.float64)
        from adfg_warp.rotations import quat_to_matrix

        out = []
        for i in range(6):
            T = np.eye(4)
            T[:3, :3] = quat_to_matrix(bq[i, 3:])
            T[:3, 3] = bq[i, :3]
            out.append(T)
        out.append(out[5] @ _link_constant(5) @ self.mount)
        return out

    def solve(self, wrist: np.ndarray, seed_q: np.ndarray | None = None, *, tol_pos: float = 1e-3,
              tol_rot_deg: float = 1.0) -> np.ndarray | None:
        """Joint angles that put the wrist at ``wrist`` (4×4 world pose), or ``None`` when the best IK solution
        misses it by more than ``tol_pos`` [m] / ``tol_rot_deg``."""
        seed_q = self.q if seed_q is None else seed_q
        self._target_p.assign(np.asarray(wrist[:3, 3], np.float32)[None])
        self._target_r.assign(np.asarray(_quat(wrist), np.float32)[None])
        self._q_in.assign(np.asarray(seed_q, np.float32)[None])
        self.solver.reset()
        self.solver.step(self._q_in, self._q_out, iterations=self.ik_iterations)
        q = self._q_out.numpy()[0].astype(np.float64)
        # the objectives are unwrapped angles: bring every joint back into (−π, π] nearest the seed
        q = seed_q + (q - seed_q + np.pi) % (2 * np.pi) - np.pi
        got = self.link_poses(q)[6]
        dp = float(np.linalg.norm(got[:3, 3] - wrist[:3, 3]))
        dR = got[:3, :3].T @ wrist[:3, :3]
        angle = float(np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1))))
        if not np.all(np.isfinite(q)) or dp > tol_pos or angle > tol_rot_deg:
            return None
        return q


def _quat(T: np.ndarray) -> np.ndarray:
    from adfg_warp.rotations import matrix_to_quat

    return matrix_to_quat(np.asarray(T[:3, :3], np.float64))
