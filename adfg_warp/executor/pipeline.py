"""One executor run: for each trial, perceive (fuse views, segment, ICP) → pick a reachable, table-free grasp
candidate → pregrasp → approach → grasp (+``flex_extra`` on inward-flexion joints) → lift → hold → SR, SR_func;
every step through the safety layer and into the MCAP log.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
import warp as wp

from adfg_warp.errors import ConfigError
from adfg_warp.executor import perception as pe
from adfg_warp.executor import supports as sp
from adfg_warp.executor import symmetry as sy
from adfg_warp.executor.grasps import Candidates
from adfg_warp.executor.mcap_log import RunLog, calibration_msg, frame_transform, point_cloud_msg, pose_msg, stamp
from adfg_warp.executor.safety import Refusal, SafetyLimits, Watchdog, check_arm, check_hand, check_wrist
from adfg_warp.hands import layout
from adfg_warp.rotations import rot6d_to_matrix


@dataclass
class TrialResult:
    trial: int
    success: bool
    func_success: bool
    reason: str
    icp: pe.IcpResult | None = None
    func_force: float = 0.0
    timings: dict = field(default_factory=dict)


def grasp_wrist(q_row: np.ndarray) -> np.ndarray:
    """4×4 wrist pose in the object frame of one grasp row."""
    T = np.eye(4)
    T[:3, :3] = rot6d_to_matrix(np.asarray(layout.rotation6d(q_row), np.float64)[None])[0]
    T[:3, 3] = layout.translation(q_row)
    return T


class Closing:
    """The hand's closing onto the object (``pipeline.closing``): ``flex_extra`` adds ``pipeline.flex_extra`` to every
    inward-flexion joint (the paper's robot); ``test`` closes as the six-axis test does (``six_axis.squeeze`` of the
    validation config, ``contact`` by default: each finger to the object's surface, then its press), so the executed
    closing is the one the grasp was validated with."""

    MODES = ("flex_extra", "test")

    def __init__(self, mode: str, spec, flex_extra: float, asset, device: str):
        from adfg_warp.usd.convert import hand_arrays_from_spec

        if mode not in self.MODES:
            raise ConfigError(f"executor config pipeline.closing = {mode!r}: use one of {', '.join(self.MODES)}")
        self.mode, self.spec, self.flex_extra, self.device = mode, spec, flex_extra, device
        self.flex = np.asarray(hand_arrays_from_spec(spec).flexion_dof, np.float64)
        if mode == "test":
            from adfg_warp.synthesis.poses import six_axis_config
            from adfg_warp.validation.squeeze import squeeze_object

            self.six_axis = six_axis_config()
            self.object = squeeze_object(asset.vertices, asset.faces)  # the candidates' asset is at its scale

    def targets(self, q: np.ndarray) -> np.ndarray:
        """Closed finger targets [dof] of grasp ``q [9 + dof]`` (object frame), before the driver's limits."""
        from adfg_warp.validation.squeeze import squeeze_targets, uniform_targets

        if self.mode == "flex_extra":  # the test's uniform squeeze at flex_extra (unclipped: the driver clips)
            return uniform_targets(np.asarray(q, np.float64)[None], self.flex, -np.inf, np.inf, self.flex_extra)[0]

        return squeeze_targets(self.spec, np.asarray(q, np.float32)[None], [self.object], np.zeros(1, np.int64),
                               self.six_axis, self.device)[0]


class Executor:
    """Runs trials on a driver with candidates from a grasp source; writes to ``log`` (a :class:`RunLog`)."""

    def __init__(self, driver, candidates: Candidates, spec, cfg: dict, log: RunLog, *, device: str = "cpu",
                 perceive_only: bool = False):
        from adfg_warp.hands.model import HandModel

        self.driver, self.cand, self.spec, self.cfg, self.log = driver, candidates, spec, cfg, log
        self.device, self.perceive_only = device, perceive_only
        self.p, self.pc = cfg["pipeline"], cfg["perception"]
        self.limits = SafetyLimits(tuple(cfg["safety"]["workspace_lower"]), tuple(cfg["safety"]["workspace_upper"]),
                                   float(cfg["safety"]["watchdog"]))
        V, F = candidates.asset.vertices, candidates.asset.faces
        self.model_mesh = wp.Mesh(wp.array(V.astype(np.float32), dtype=wp.vec3, device=device),
                                  wp.array(F.astype(np.int32).reshape(-1), dtype=int, device=device))
        self.rest = pe.resting_rotations(V, F, int(self.pc["rest_starts"]))
        self.hand_model = HandModel.from_spec(spec, device)
        self.closing = Closing(str(self.p["closing"]), spec, float(self.p["flex_extra"]), candidates.asset, device)
        self.sym = sy.find_symmetry(V, F, self.model_mesh, device=device)
        if self.sym is not None and int(self.p["symmetry_turns"]) > 0:
            self.cand = sy.turned_candidates(candidates, self.hand_model, self.sym, self.model_mesh,
                                             turns=int(self.p["symmetry_turns"]), device=device)
        self.log.log(0.0, "info", f"candidates: {self.cand.source} ({len(self.cand.q)}); symmetry: " +
                     ("none" if self.sym is None else f"{360 / self.sym.order:g}° turns about "
                      f"{np.round(self.sym.axis, 3).tolist()}"))

    # --- logging helpers ----------------------------------------------------------------------------------------
    def _phase(self, trial: int, name: str) -> None:
        self.log.log(self.driver.now(), "info", f"trial {trial}: {name}")

    def _tf(self) -> None:
        t = self.driver.now()
        msgs = [frame_transform(t, "world", name, T) for name, T in self.driver.link_poses().items()]
        if msgs:
            self.log.write("/tf", "foxglove.FrameTransforms", t, {"transforms": msgs})
        js = self.driver.joint_state()
        self._joints("/joint_states", js.arm, js.hand)

    def _joints(self, topic: str, arm: np.ndarray, hand: np.ndarray) -> None:
        names = list(self.driver.arm_limits.names) + list(self.spec.dof_names)
        self.log.write(topic, "adfg_warp.JointState", self.driver.now(),
                       {"timestamp": stamp(self.driver.now()), "name": names,
                        "position": [float(x) for x in np.concatenate([arm, hand])], "velocity": []})

    def _captures(self):
        """Every view's cloud (logged) → (their points together [N, 3], the frames)."""
        frames = self.driver.capture()
        t = self.driver.now()
        for f in frames:
            self.log.write(f"/camera/{f.name}/points", "foxglove.PointCloud", t, point_cloud_msg(t, f.points))
        calibrated = [f for f in frames if f.width > 0]
        for f in calibrated:
            self.log.write(f"/camera/{f.name}/calib", "foxglove.CameraCalibration", t,
                           calibration_msg(t, f"camera/{f.name}", f.intrinsics, f.width, f.height))
        if calibrated:
            self.log.write("/tf", "foxglove.FrameTransforms", t, {"transforms": [
                frame_transform(t, "world", f"camera/{f.name}", f.extrinsics) for f in calibrated]})
        cloud = np.concatenate([f.points for f in frames]).astype(np.float64) if frames else np.zeros((0, 3))
        return cloud, frames

    def _segment(self, points: np.ndarray) -> np.ndarray:
        return pe.segment_object(np.asarray(points, np.float64), self.driver.table_height,
                                 margin=float(self.pc["table_margin"]), supports=sp.boxes_of(self.driver))

    def _scene(self, trial: int, T_obj: np.ndarray, wrists: list[np.ndarray]) -> None:
        t = self.driver.now()
        ext = self.cand.asset.vertices.max(axis=0) - self.cand.asset.vertices.min(axis=0)
        h = self.driver.table_height
        table = np.eye(4)
        table[2, 3] = h - 0.01
        solids = [{"pose": pose_msg(table), "size": {"x": 1.5, "y": 1.5, "z": 0.02},
                   "color": {"r": 0.6, "g": 0.5, "b": 0.4, "a": 1.0}}]
        for x, y, top, hu, hv, yaw in sp.boxes_of(self.driver):  # the supports
            B = np.eye(4)
            B[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
            B[:3, 3] = [x, y, 0.5 * (top + h)]
            solids.append({"pose": pose_msg(B), "size": {"x": 2 * hu, "y": 2 * hv, "z": top - h},
                           "color": {"r": 0.45, "g": 0.4, "b": 0.35, "a": 1.0}})
        obj = {"pose": pose_msg(T_obj), "size": dict(zip("xyz", map(float, ext))),
               "color": {"r": 0.5, "g": 0.5, "b": 0.5, "a": 0.6}}
        spheres = [{"pose": pose_msg(W), "size": {"x": 0.02, "y": 0.02, "z": 0.02},
                    "color": {"r": 0.1, "g": 0.4, "b": 1.0, "a": 0.8}} for W in wrists]
        ents = [{"timestamp": stamp(t), "frame_id": "world", "id": f"trial{trial}/{name}", "lifetime": stamp(0),
                 "frame_locked": False, "metadata": [], "cubes": cubes, "spheres": sph, "triangles": []}
                for name, cubes, sph in (("table", solids, []), ("object_icp", [obj], []),
                                         ("grasp_candidates", [], spheres))]
        self.log.write("/scene", "foxglove.SceneUpdate", t, {"deletions": [], "entities": ents})

    # --- perception ---------------------------------------------------------------------------------------------
    def perceive(self, trial: int) -> pe.IcpResult | None:
        """Capture, segment and fuse (``timings["perception_s"]``), then ICP and, for a symmetric model, the roll
        about its axis (``timings["icp_s"]``)."""
        t0 = time.perf_counter()
        cloud, frames = self._captures()
        pts = pe.voxel_downsample(self._segment(cloud), float(self.pc["voxel"]))
        self.timings = {"perception_s": time.perf_counter() - t0}
        if len(pts) < 20:
            self.log.log(self.driver.now(), "error", f"trial {trial}: perception found {len(pts)} object points")
            return None
        starts = pe.start_poses(pts.mean(axis=0), self.cand.asset.vertices, int(self.pc["yaw_starts"]), self.rest)
        res = pe.icp(self.model_mesh, pts, starts, iterations=int(self.pc["iterations"]),
                     trim_start=float(self.pc["trim_start"]), trim_end=float(self.pc["trim_end"]),
                     inlier_dist=float(self.pc["inlier_dist"]), device=self.device)
        roll = {}
        calibrated = [f for f in frames if f.width > 0]
        if self.sym is not None and int(self.pc["roll_steps"]) > 0 and calibrated:
            views = [replace(f, points=self._segment(f.points)) for f in calibrated]
            pose, score, before = sy.refine_roll(res.pose, views, self.model_mesh, self.sym, pts,
                                                 steps=int(self.pc["roll_steps"]), trim=float(self.pc["trim_end"]),
                                                 device=self.device)
            res = pe.rescore(self.model_mesh, pts, pose, res, inlier_dist=float(self.pc["inlier_dist"]),
                             device=self.device)
            roll = {"roll_score": score, "roll_score_icp": before}
        t = self.driver.now()
        self.log.write("/perception/icp", "adfg_warp.IcpResult", t,
                       {"timestamp": stamp(t), "trial": trial, "pose": pose_msg(res.pose), "fitness": res.fitness,
                        "residual": res.residual, "points": res.points, "starts": res.starts, **roll})
        self.log.flush()  # a run killed from here on keeps its perception
        self.timings["icp_s"] = time.perf_counter() - t0 - self.timings["perception_s"]
        return res

    # --- selection ----------------------------------------------------------------------------------------------
    def _clear_of_support(self, q_rows: np.ndarray, T_obj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per grasp row: (every hand surface point ``table_clearance`` above the table, none inside a support box
        grown by it)."""
        from adfg_warp.executor.grasps import hand_points

        pts, _ = hand_points(self.hand_model, q_rows, self.device)
        world = np.einsum("ij,bpj->bpi", T_obj[:3, :3], pts) + T_obj[:3, 3]
        clear = float(self.p["table_clearance"])
        table = world[:, :, 2].min(axis=1) > self.driver.table_height + clear
        return table, ~sp.in_boxes(world, sp.boxes_of(self.driver), clear).any(axis=1)

    def select(self, T_obj: np.ndarray, trial: int = 0):
        """The first candidate (best first) whose grasp and pregrasp hand clear the table and the support, whose
        pregrasp, grasp and lift wrist poses lie in the workspace and which the arm reaches; at most
        ``max_candidates`` are tried for reachability (IK), and every refused one is logged with why. Returns
        ``(index, [pregrasp, grasp, lift] wrist poses, [their arm joints])`` or ``None``."""
        q = self.cand.q
        pre_q = q.copy()
        walls = []
        for k in range(len(q)):
            W = grasp_wrist(q[k])
            back = W.copy()
            away = W[:3, 3] / max(float(np.linalg.norm(W[:3, 3])), 1e-9)  # from the object centre to the wrist
            back[:3, 3] += float(self.p["pregrasp_retreat"]) * away
            pre_q[k, :3] = back[:3, 3]
            walls.append((W, back))
        table_g, post_g = self._clear_of_support(q, T_obj)
        table_p, post_p = self._clear_of_support(pre_q, T_obj)
        why = {"table": 0, "support": 0, "workspace": 0, "ik": 0}
        tried, refused = 0, []
        for k in range(len(q)):
            if not (table_g[k] and table_p[k]):
                why["table"] += 1
                refused.append(f"{k}: {'grasp' if not table_g[k] else 'pregrasp'} hand below the table")
                continue
            if not (post_g[k] and post_p[k]):
                why["support"] += 1
                refused.append(f"{k}: {'grasp' if not post_g[k] else 'pregrasp'} hand in the support")
                continue
            if tried >= int(self.p["max_candidates"]):
                break
            W, back = walls[k]
            grasp, pre = T_obj @ W, T_obj @ back
            lift = grasp.copy()
            lift[2, 3] += float(self.p["lift_height"])
            try:
                for P in (pre, grasp, lift):
                    check_wrist(P, self.limits)
            except Refusal as exc:
                why["workspace"] += 1
                refused.append(f"{k}: {exc}")
                continue
            tried += 1
            sols, seed = [], None
            for name, P in zip(("pregrasp", "grasp", "lift"), (pre, grasp, lift)):  # each seeded by the previous
                seed = self.driver.solve_ik(P, seed)
                if seed is None:
                    refused.append(f"{k}: arm does not reach the {name}")
                    break
                sols.append(seed)
            if len(sols) == 3:
                if refused:
                    self.log.log(self.driver.now(), "info", f"trial {trial}: refused candidates: " + "; ".join(refused))
                return k, [pre, grasp, lift], sols
            why["ik"] += 1
        if refused:
            self.log.log(self.driver.now(), "info", f"trial {trial}: refused candidates: " + "; ".join(refused))
        self.log.log(self.driver.now(), "warning", f"no reachable candidate of {len(q)}: {why['table']} hit the "
                     f"table, {why['support']} the support, {why['workspace']} leave the workspace, {why['ik']} out of "
                     f"the arm's reach ({tried} tried)")
        return None

    # --- motions ------------------------------------------------------------------------------------------------
    def _arm(self, trial: int, name: str, wrist: np.ndarray, arm_q: np.ndarray) -> None:
        now = self.driver.joint_state().arm
        vel = np.asarray(self.driver.arm_limits.velocity)
        duration = max(float(self.p["move_time"]), 1.25 * float(np.max(np.abs(arm_q - now) / vel)))
        check_wrist(wrist, self.limits)
        check_arm(arm_q, now, duration, self.driver.arm_limits)
        self._phase(trial, name)
        self._joints("/joint_commands", arm_q, self.driver.joint_state().hand)
        with Watchdog(name, duration * self.limits.watchdog + 1.0, self.driver.now):
            self.driver.move_arm(arm_q, duration)
        self._tf()

    def _hand(self, trial: int, name: str, hand_q: np.ndarray, duration: float) -> None:
        check_hand(hand_q, self.driver.hand_lower, self.driver.hand_upper)
        self._phase(trial, name)
        self._joints("/joint_commands", self.driver.joint_state().arm, hand_q)
        with Watchdog(name, duration * self.limits.watchdog + 1.0, self.driver.now):
            self.driver.move_hand(hand_q, duration)
        self._tf()

    def trial(self, k: int) -> TrialResult:
        d = self.driver
        d.begin_trial(k)
        self._phase(k, "perceive")
        self.log.write("/supports", "adfg_warp.Supports", d.now(), {"timestamp": stamp(d.now()), "trial": k,
                                                                   "boxes": sp.boxes_of(d)})
        self._tf()
        res = self.perceive(k)
        if res is None or res.fitness < float(self.pc["min_fitness"]):
            return self._outcome(TrialResult(k, False, False, "pose not found", res, timings=self.timings))
        t0 = time.perf_counter()
        pick = self.select(res.pose, k)
        timings = {**self.timings, "selection_s": time.perf_counter() - t0}
        self._scene(k, res.pose, [res.pose @ grasp_wrist(r) for r in self.cand.q])
        if pick is None:
            return self._outcome(TrialResult(k, False, False, "no reachable candidate", res, timings=timings))
        if self.perceive_only:
            return TrialResult(k, False, False, "perception only", res, timings=timings)
        idx, (pre, grasp, lift), (q_pre, q_grasp, q_lift) = pick
        joints = np.asarray(layout.joints(self.cand.q[idx]), np.float64)
        closed = np.clip(self.closing.targets(self.cand.q[idx]), d.hand_lower, d.hand_upper)
        self.log.log(d.now(), "info", f"trial {k}: {self.cand.describe(idx)} of {self.cand.source}")
        self._hand(k, "preshape", np.clip(joints, d.hand_lower, d.hand_upper), float(self.p["close_time"]))
        self._arm(k, "pregrasp", pre, q_pre)
        self._arm(k, "approach", grasp, q_grasp)
        self._hand(k, "grasp", closed, float(self.p["close_time"]))
        self._arm(k, "lift", lift, q_lift)
        self._phase(k, "hold")
        d.wait(float(self.p["hold_time"]))
        self._tf()
        force = d.forces()
        t = d.now()
        self.log.write("/forces", "adfg_warp.ForceReading", t, {"timestamp": stamp(t), "name": list(force),
                                                               "force": [float(v) for v in force.values()]})
        obj = self._segment(self._captures()[0])
        support = max([d.table_height] + [b[2] for b in sp.boxes_of(d)])
        held = len(obj) >= 20 and float(np.percentile(obj[:, 2], 2)) > support + float(self.p["held_min_rise"])
        func = held and force.get("functional", 0.0) > float(self.p["func_force_threshold"])
        reason = "held" if held else "dropped"
        return self._outcome(TrialResult(k, held, func, reason, res, force.get("functional", 0.0), timings))

    def _outcome(self, r: TrialResult) -> TrialResult:
        t = self.driver.now()
        self.log.write("/outcome", "adfg_warp.TrialOutcome", t, {"timestamp": stamp(t), "trial": r.trial,
                                                                 "success": r.success, "func_success": r.func_success,
                                                                 "reason": r.reason, "func_force": r.func_force,
                                                                 **r.timings})
        self.log.log(t, "info" if r.success else "warning",
                     f"trial {r.trial}: {'SR' if r.success else 'fail'} ({r.reason}), func_success={r.func_success}")
        self.log.flush()
        return r
