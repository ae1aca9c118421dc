"""The simulated robot (the default driver): a UR5e-like arm (:mod:`~adfg_warp.executor.arm`, Newton IK) carrying
the hand, a table with a thin post on it, the object standing on the post at a random resting pose (a post rather
than the table top, so that grasps wrapping the object's lower part stay clear of the support), depth cameras
ray-casting the scene (:mod:`~adfg_warp.executor.camera`), and Newton contact physics for the hand and the object
once the fingers close.

The arm is kinematic: a commanded motion puts its joints at the target after ``duration`` (the speed limits were
checked by the safety layer). Contact physics is the validation stage's Newton world (our USD hand articulation,
the object as a free 1 kg body with its triangle-mesh collider, SolverMuJoCo) in the wrist frame: when the fingers
are commanded to close, the object enters it at its true pose relative to the wrist; while the arm lifts and holds,
gravity acts on the object as a force along the world's −z seen from the wrist (the hand moves slowly, so the
wrist frame is nearly inertial), and the table no longer supports it. The force sensor reads the functional
finger's contact force on the object's functional part (the validation readout), averaged over each motion.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import warp as wp

from adfg_warp.executor.arm import JOINT_LIMIT, JOINT_NAMES, VELOCITY_LIMIT, Arm
from adfg_warp.executor.camera import CameraModel, capture_view, look_at
from adfg_warp.executor.driver import ArmLimits, CameraFrame, JointState
from adfg_warp.executor.perception import resting_rotations
from adfg_warp.hands import layout
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.rotations import matrix_from_axis_angle, quat_to_matrix

GRAVITY = 9.81


def _mesh(vertices: np.ndarray, faces: np.ndarray, device: str) -> wp.Mesh:
    return wp.Mesh(points=wp.array(np.asarray(vertices, np.float32), dtype=wp.vec3, device=device),
                   indices=wp.array(np.asarray(faces, np.int32).reshape(-1), dtype=int, device=device))


class SimDriver:
    """:class:`~adfg_warp.executor.driver.RobotDriver` on a Newton/Warp simulation (``configs/executor.yaml`` →
    ``sim``)."""

    table_height = 0.0

    def __init__(self, spec, asset: ObjectAsset, cfg: dict, *, seed: int = 0, device: str = "cpu"):
        from adfg_warp.usd.convert import hand_arrays_from_spec
        from adfg_warp.validation.config import SixAxisConfig
        from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

        self.spec, self.asset, self.cfg, self.device = spec, asset, cfg, device
        self.rng = np.random.default_rng(seed)
        self.dt = float(cfg["physics_dt"])
        self.physics = replace(SixAxisConfig.from_dict(cfg["physics"]), dt=self.dt)
        self.hand = hand_arrays_from_spec(spec)
        self.hand_usd = hand_stage(self.hand, self.physics)
        self.inputs = object_inputs(asset, self.physics)
        self.func_links = functional_links(spec, self.hand)
        self.arm = Arm(base=np.eye(4), mount=np.eye(4), device=device, ik_seeds=int(cfg["ik_seeds"]))
        self.arm_limits = ArmLimits(np.full(6, -JOINT_LIMIT), np.full(6, JOINT_LIMIT), VELOCITY_LIMIT.copy(),
                                    JOINT_NAMES)
        self.hand_lower = np.asarray(self.hand.joint_lower, np.float64)
        self.hand_upper = np.asarray(self.hand.joint_upper, np.float64)
        self.camera = CameraModel(**cfg["camera"])
        self.pedestal = tuple(float(v) for v in cfg["pedestal"])
        self.rest = resting_rotations(asset.vertices, asset.faces, 3)
        self.time = 0.0
        self.hand_q = np.clip(np.zeros(self.hand.dof_count), self.hand_lower, self.hand_upper)
        self.sim = None
        self.lifted = False
        self.func_force = 0.0
        self.object_T = np.eye(4)

    # --- trial set-up -------------------------------------------------------------------------------------------
    def begin_trial(self, trial: int) -> None:
        """The object standing on the post at a random resting pose (one of its three most probable, random yaw),
        its lowest point within ``object_offset`` of the post's axis; the arm at home; the hand open."""
        from adfg_warp.executor.arm import HOME

        R = matrix_from_axis_angle(np.array([0.0, 0.0, 1.0]), self.rng.uniform(0, 2 * np.pi)) @ \
            self.rest[int(self.rng.integers(len(self.rest)))]
        V = self.asset.vertices @ R.T
        low = V[V[:, 2] < V[:, 2].min() + 1e-3].mean(axis=0)
        x, y, top, _ = self.pedestal
        r = float(self.cfg["object_offset"]) * np.sqrt(self.rng.random())
        a = self.rng.uniform(0, 2 * np.pi)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = [x + r * np.cos(a) - low[0], y + r * np.sin(a) - low[1], top - V[:, 2].min()]
        self.object_T = T
        self.arm.q = HOME.copy()
        self.hand_q = np.clip(np.zeros(self.hand.dof_count), self.hand_lower, self.hand_upper)
        self.sim, self.lifted, self.func_force = None, False, 0.0

    # --- reading ------------------------------------------------------------------------------------------------
    def now(self) -> float:
        return self.time

    def joint_state(self) -> JointState:
        return JointState(self.arm.q.copy(), self.hand_q.copy())

    def wrist_pose(self) -> np.ndarray:
        return self.arm.link_poses()[6]

    def link_poses(self) -> dict[str, np.ndarray]:
        poses = self.arm.link_poses()
        out = {f"arm/{n}": T for n, T in zip(JOINT_NAMES, poses[:6])}
        out["wrist"] = poses[6]
        out["object_true"] = self.object_pose()
        return out

    def object_pose(self) -> np.ndarray:
        """True object pose (4×4, world)."""
        if self.sim is None:
            return self.object_T
        bq = self.sim.state_0.body_q.numpy()[self.sim.obj_rows[0]].astype(np.float64)
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(bq[3:])
        T[:3, 3] = bq[:3]
        return self.wrist_pose() @ T

    def scene_mesh(self) -> wp.Mesh:
        """Table top (a 3 × 3 m square), the post (a square prism of half-width ``radius``) and the object at its
        true pose, one Warp mesh (world frame)."""
        import trimesh

        T = self.object_pose()
        V = self.asset.vertices @ T[:3, :3].T + T[:3, 3]
        h = self.table_height
        table = np.array([[-1.5, -1.5, h], [1.5, -1.5, h], [1.5, 1.5, h], [-1.5, 1.5, h]])
        x, y, top, r = self.pedestal
        post = trimesh.creation.box(extents=(2 * r, 2 * r, top - h))
        pv = np.asarray(post.vertices) + [x, y, 0.5 * (top + h)]
        faces = np.concatenate([self.asset.faces, len(V) + np.array([[0, 1, 2], [0, 2, 3]]),
                                len(V) + 4 + np.asarray(post.faces)])
        return _mesh(np.concatenate([V, table, pv]), faces, self.device)

    def capture(self) -> list[CameraFrame]:
        mesh = self.scene_mesh()
        centre = np.array([self.pedestal[0], self.pedestal[1], self.pedestal[2] + 0.05])
        views = int(self.cfg["views"])
        out = []
        for k in range(views):
            a = 2 * np.pi * k / views + float(self.cfg["camera_azimuth0"])
            eye = centre + np.array([self.cfg["camera_distance"] * np.cos(a), self.cfg["camera_distance"] * np.sin(a),
                                     self.cfg["camera_height"]])
            E = look_at(eye, centre)
            _, pts = capture_view(mesh, self.camera, E, self.rng, self.device)
            out.append(CameraFrame(f"view{k}", pts.astype(np.float32), self.camera.intrinsics, E, self.camera.width,
                                   self.camera.height))
        return out

    def forces(self) -> dict[str, float]:
        return {"functional": float(self.func_force)}

    # --- commanding ---------------------------------------------------------------------------------------------
    def solve_ik(self, wrist: np.ndarray, seed: np.ndarray | None = None) -> np.ndarray | None:
        return self.arm.solve(wrist, seed)

    def move_arm(self, arm_q: np.ndarray, duration: float) -> None:
        self.arm.q = np.asarray(arm_q, np.float64).copy()
        if self.sim is not None:
            self.lifted = True  # the arm carries the object: the table no longer holds it
        self._advance(duration)

    def move_hand(self, hand_q: np.ndarray, duration: float) -> None:
        hand_q = np.asarray(hand_q, np.float64)
        if self.sim is None and self._near_object():
            self._start_contact(hand_q)
        elif self.sim is not None:
            self._set_targets(hand_q)
        self.hand_q = hand_q.copy()
        self._advance(duration)

    def wait(self, seconds: float) -> None:
        self._advance(seconds)

    def stop(self) -> None:
        """The simulated arm stops where it is (nothing is in motion between calls)."""

    # --- physics ------------------------------------------------------------------------------------------------
    def _near_object(self) -> bool:
        p_obj = np.linalg.inv(self.object_T) @ np.append(self.wrist_pose()[:3, 3], 1.0)
        return float(np.linalg.norm(p_obj[:3])) < 2.0 * self.asset.extent + 0.1

    def _start_contact(self, target: np.ndarray) -> None:
        from adfg_warp.validation.simulation import Simulation

        rel = np.linalg.inv(self.object_T) @ self.wrist_pose()  # wrist in the true object frame
        q = layout.make_q(rel[:3, 3][None], rel[:3, :3][None],
                          self.hand_q[None]).astype(np.float32)
        self.sim = Simulation(self.hand, self.hand_usd, [self.inputs], np.zeros(1, np.int64), self.func_links, q,
                              self.physics, self.device, None)
        self._set_targets(target)

    def _set_targets(self, target: np.ndarray) -> None:
        ctrl = self.sim.control.joint_target_q.numpy()
        ctrl[self.sim.world.hand.dof_coord] = np.clip(target, self.hand_lower, self.hand_upper)
        self.sim.control.joint_target_q.assign(ctrl)

    def _advance(self, seconds: float) -> None:
        steps = max(1, int(round(seconds / self.dt)))
        self.time += steps * self.dt
        if self.sim is None:
            return
        force = None
        if self.lifted:
            g_wrist = self.wrist_pose()[:3, :3].T @ np.array([0.0, 0.0, -GRAVITY * self.physics.object_mass])
            force = g_wrist[None].astype(np.float32)
        func = self.sim.advance(steps, force, sample_func=True)
        self.func_force = float(func.max()) if func.size else 0.0
