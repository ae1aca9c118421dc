"""The simulated robot (the default driver): a UR5e-like arm (:mod:`~adfg_warp.executor.arm`, Newton IK) carrying
the hand, a table with the object's support on it (``sim.support``, :mod:`~adfg_warp.executor.supports`: a post
narrower than the object's underside, :func:`post_half_width`, under its centre of mass; or two posts or V-blocks
under its ends, fitted to it), the object on it at a random resting pose (a support rather than the table top, so
that grasps wrapping the object's lower part stay clear of it), depth cameras ray-casting
the scene (:mod:`~adfg_warp.executor.camera`), and Newton contact physics for the hand and the object once the
fingers close. Trial ``k`` draws its pose and its camera noise from its own generator, seeded by ``(seed, k)``.

The arm is kinematic: a commanded motion puts its joints at the target after ``duration`` (the speed limits were
checked by the safety layer). Contact physics is the validation stage's Newton world (our USD hand articulation,
the object as a free 1 kg body with its triangle-mesh collider, SolverMuJoCo) in the wrist frame: when the fingers
are commanded to close, the object enters it at its true pose relative to the wrist, and the finger targets move
linearly from where they are to the commanded ones over the motion's duration (a hand controller's interpolation).
While the arm carries the object, its weight acts on it as a force along the world's −z seen from the wrist, plus
the inertial force of the wrist's acceleration along a minimum-jerk profile of each arm motion (the wrist frame
accelerates; its rotation during the lift is none), and the support no longer holds it. The force sensor reads the
functional finger's contact force on the object's functional part (the validation readout): the largest sample of
the last stepped chunk (10 steps).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import warp as wp

from adfg_warp.executor import supports as sp
from adfg_warp.executor.arm import JOINT_LIMIT, JOINT_NAMES, VELOCITY_LIMIT, Arm
from adfg_warp.executor.camera import CameraModel, capture_view, look_at
from adfg_warp.executor.driver import ArmLimits, CameraFrame, JointState
from adfg_warp.executor.perception import resting_rotations
from adfg_warp.hands import layout
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.rotations import matrix_from_axis_angle, quat_to_matrix

GRAVITY = 9.81
CHUNK_STEPS = 10
"""Physics steps between two updates of the finger targets and of the inertial force during a motion."""


def post_half_width(vertices: np.ndarray, rotations: list[np.ndarray], *, band: float, share: float,
                    lower: float, upper: float) -> float:
    """The post's half-width [m] for an object: ``share`` × half the narrowest horizontal width of its underside
    (its vertices within ``band`` [m] of its lowest point; widths over 36 directions), the smallest over its
    resting ``rotations``, clamped to ``[lower, upper]``. A lab's stand for the object: narrower than what rests on
    it, so that fingers wrapping the object's lower part pass beside it, but not narrower than ``lower``."""
    a = np.linspace(0.0, np.pi, 36, endpoint=False)
    dirs = np.stack([np.cos(a), np.sin(a)], axis=1)
    half = np.inf
    for R in rotations:
        V = np.asarray(vertices, np.float64) @ R.T
        proj = V[V[:, 2] < V[:, 2].min() + band, :2] @ dirs.T
        half = min(half, 0.5 * float((proj.max(axis=0) - proj.min(axis=0)).min()))
    return float(np.clip(share * half, lower, upper))


def min_jerk(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk profile at normalised times ``tau`` ∈ [0, 1]: (position share, its second derivative in
    ``tau``)."""
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5, 60 * tau - 180 * tau**2 + 120 * tau**3


def _mesh(vertices: np.ndarray, faces: np.ndarray, device: str) -> wp.Mesh:
    return wp.Mesh(points=wp.array(np.asarray(vertices, np.float32), dtype=wp.vec3, device=device),
                   indices=wp.array(np.asarray(faces, np.int32).reshape(-1), dtype=int, device=device))


class SimDriver:
    """:class:`~adfg_warp.executor.driver.RobotDriver` on a Newton/Warp simulation (``configs/executor.yaml`` →
    ``sim``)."""

    table_height = 0.0

    def __init__(self, spec, asset: ObjectAsset, cfg: dict, *, seed: int = 0, device: str = "cpu"):
        from adfg_warp.errors import ConfigError
        from adfg_warp.usd.convert import hand_arrays_from_spec
        from adfg_warp.validation.config import SixAxisConfig
        from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

        self.spec, self.asset, self.cfg, self.device, self.seed = spec, asset, cfg, device, int(seed)
        self.rng = np.random.default_rng([self.seed, 0])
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
        self.rest = resting_rotations(asset.vertices, asset.faces, 3)
        x, y, top, widest = (float(v) for v in cfg["pedestal"])
        lower = float(cfg["pedestal_min"])
        if not 0.0 < lower <= widest:
            raise ConfigError(f"executor config sim.pedestal_min = {lower!r}: must be in (0, the pedestal's "
                              f"half-width {widest!r}]")
        half = post_half_width(asset.vertices, self.rest, band=float(cfg["pedestal_band"]),
                               share=float(cfg["pedestal_share"]), lower=lower, upper=widest)
        self.stand, self.half = (x, y, top), half
        self.support = str(cfg["support"])
        if self.support not in sp.KINDS:
            raise ConfigError(f"executor config sim.support = {self.support!r}: expected one of {', '.join(sp.KINDS)}")
        self.pedestal = (x, y, top, half) if self.support == "post" else None
        self.supports = [] if self.pedestal is None else [sp.post_box(self.pedestal)]
        self.com = np.asarray(self.inputs.com_local, np.float64)  # the physics' own (usd.mass), in the model frame
        self.fitted = [] if self.support == "post" else sp.stands(
            self.support, asset.vertices, asset.faces, self.com, self.rest, half, band=float(cfg["pedestal_band"]),
            share=float(cfg["pedestal_share"]), lower=lower)
        self.time = 0.0
        self.hand_q = np.clip(np.zeros(self.hand.dof_count), self.hand_lower, self.hand_upper)
        self.sim = None
        self.lifted = False
        self.func_force = 0.0
        self.object_T = np.eye(4)

    # --- trial set-up -------------------------------------------------------------------------------------------
    def begin_trial(self, trial: int) -> None:
        """The object on its support at a random resting pose (one of its three most probable, random yaw), its
        centre of mass within ``object_offset`` (and the post's half-width) of the stand's axis: over the post, or
        with the fitted supports of that resting pose turned and moved with it (``supports``); the arm at home; the
        hand open. The pose and this trial's camera noise come from a generator seeded by ``(seed, trial)``, the
        same pose whatever the support."""
        from adfg_warp.executor.arm import HOME

        self.rng = np.random.default_rng([self.seed, int(trial)])
        yaw = self.rng.uniform(0, 2 * np.pi)
        rest = int(self.rng.integers(len(self.rest)))
        R = matrix_from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw) @ self.rest[rest]
        V = self.asset.vertices @ R.T
        com = R @ self.com
        x, y, top = self.stand
        r = min(float(self.cfg["object_offset"]), self.half) * np.sqrt(self.rng.random())
        a = self.rng.uniform(0, 2 * np.pi)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = [x + r * np.cos(a) - com[0], y + r * np.sin(a) - com[1], top - V[:, 2].min()]
        self.object_T = T
        if self.fitted:  # the object's own stand for this resting pose, turned and moved with it
            self.supports = sp.place(self.fitted[rest], yaw, (T[0, 3], T[1, 3], top))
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
        """Table top (a 3 × 3 m square), the support boxes and the object at its true pose, one Warp mesh (world
        frame)."""
        T = self.object_pose()
        V = self.asset.vertices @ T[:3, :3].T + T[:3, 3]
        h = self.table_height
        table = np.array([[-1.5, -1.5, h], [1.5, -1.5, h], [1.5, 1.5, h], [-1.5, 1.5, h]])
        bv, bf = sp.box_mesh(self.supports, h)
        faces = np.concatenate([self.asset.faces, len(V) + np.array([[0, 1, 2], [0, 2, 3]]), len(V) + 4 + bf])
        return _mesh(np.concatenate([V, table, bv]), faces, self.device)

    def capture(self) -> list[CameraFrame]:
        mesh = self.scene_mesh()
        centre = np.array([self.stand[0], self.stand[1], self.stand[2] + 0.05])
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
        start = self.wrist_pose()[:3, 3]
        self.arm.q = np.asarray(arm_q, np.float64).copy()
        if self.sim is None:
            self._advance(duration)
            return
        self.lifted = True  # the arm carries the object: the support no longer holds it
        travel = self.wrist_pose()[:3, 3] - start
        steps = max(1, int(round(duration / self.dt)))
        for lo in range(0, steps, CHUNK_STEPS):  # the wrist's acceleration along a minimum-jerk profile
            n = min(CHUNK_STEPS, steps - lo)
            _, acc = min_jerk(np.array((lo + 0.5 * n) / steps))
            self._advance_steps(n, travel * float(acc) / (steps * self.dt) ** 2)

    def move_hand(self, hand_q: np.ndarray, duration: float) -> None:
        hand_q = np.asarray(hand_q, np.float64)
        start = self.hand_q.copy()
        if self.sim is None and self._near_object():
            self._start_contact(start)
        self.hand_q = hand_q.copy()
        if self.sim is None:
            self._advance(duration)
            return
        steps = max(1, int(round(duration / self.dt)))
        for lo in range(0, steps, CHUNK_STEPS):  # the targets move linearly over the motion
            n = min(CHUNK_STEPS, steps - lo)
            self._set_targets(start + (hand_q - start) * (lo + n) / steps)
            self._advance_steps(n, np.zeros(3))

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
        self._advance_steps(max(1, int(round(seconds / self.dt))), np.zeros(3))

    def _advance_steps(self, steps: int, wrist_acc: np.ndarray) -> None:
        """``steps`` physics steps with the wrist accelerating at ``wrist_acc`` [m/s², world]: the object's weight
        (once lifted) and its inertial force, both seen from the wrist."""
        self.time += steps * self.dt
        if self.sim is None:
            return
        force = None
        if self.lifted:
            g = np.array([0.0, 0.0, -GRAVITY]) - wrist_acc
            force = (self.wrist_pose()[:3, :3].T @ (g * self.physics.object_mass))[None].astype(np.float32)
        func = self.sim.advance(steps, force, sample_func=True)
        self.func_force = float(func.max()) if func.size else 0.0
