"""The replay driver: plays a logged run back through the same pipeline. Each trial's captures (the point clouds
logged at one time stamp form one capture) come back from the log in order, so perception, ICP and candidate
selection re-run offline on exactly the logged data; motions are not replayed (the pipeline runs perceive-only),
and joint states and wrist poses are the logged ones."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from adfg_warp.executor.driver import ArmLimits, CameraFrame, JointState
from adfg_warp.executor.mcap_log import LogError, points_from_msg, pose_from_msg, read_log
from adfg_warp.executor.supports import post_box


class ReplayDriver:
    """:class:`~adfg_warp.executor.driver.RobotDriver` over a run log written by ``adfg-warp execute``."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.log = read_log(self.path)
        run = self.log.metadata.get("run")
        if run is None:
            raise LogError(f"{path}: no 'run' metadata; not a log written by adfg-warp execute")
        self.run = run
        self.table_height = float(json.loads(run["table_height"]))
        ped = json.loads(run.get("pedestal", "null"))
        self.pedestal = None if ped is None else tuple(ped)
        # each trial's support boxes as logged (/supports); a log written before them: its one post in every trial
        self.logged = {int(m["trial"]): [tuple(b) for b in m["boxes"]] for m in self.log.topic("/supports")}
        self.post = [] if self.pedestal is None else [post_box(self.pedestal)]
        self.supports = self.post
        lim = json.loads(run["arm_limits"])
        self.arm_limits = ArmLimits(np.array(lim["lower"]), np.array(lim["upper"]), np.array(lim["velocity"]),
                                    tuple(lim["names"]))
        self.hand_lower = np.array(json.loads(run["hand_lower"]))
        self.hand_upper = np.array(json.loads(run["hand_upper"]))
        self.trials: list[list[list[tuple[str, int, dict]]]] = []
        trial = -1
        self.cameras: dict[tuple[int, str], np.ndarray] = {}  # (stamp, camera frame) → camera-to-world pose
        for topic, t, msg in self.log.messages:
            if topic == "/tf":
                for tr in msg["transforms"]:
                    if tr["child_frame_id"].startswith("camera/"):
                        self.cameras[(t, tr["child_frame_id"])] = pose_from_msg(
                            {"position": tr["translation"], "orientation": tr["rotation"]})
            if topic == "/log" and msg["message"].endswith(": perceive"):
                trial += 1
                self.trials.append([])
            elif topic.startswith("/camera/") and trial >= 0:
                caps = self.trials[trial]
                if not caps or caps[-1][0][1] != t:
                    caps.append([])
                caps[-1].append((topic, t, msg))
        self.icp = self.log.topic("/perception/icp")
        self.cursor: list = []
        self.time = 0.0

    def begin_trial(self, trial: int) -> None:
        if trial >= len(self.trials):
            raise LogError(f"{self.path}: the log holds {len(self.trials)} trial(s); trial {trial} asked for")
        self.cursor = list(self.trials[trial])
        self.supports = self.logged.get(trial, self.post)

    def now(self) -> float:
        return self.time

    def joint_state(self) -> JointState:
        return JointState(np.zeros(len(self.arm_limits.names)), np.clip(0.0, self.hand_lower, self.hand_upper))

    def wrist_pose(self) -> np.ndarray:
        return np.eye(4)

    def link_poses(self) -> dict[str, np.ndarray]:
        return {}

    def capture(self) -> list[CameraFrame]:
        if not self.cursor:
            raise LogError(f"{self.path}: no more logged captures in this trial")
        cap = self.cursor.pop(0)
        self.time = cap[0][1] * 1e-9
        calib = {topic.split("/")[2]: msg for topic, _, msg in cap if topic.endswith("/calib")}
        out = []
        for topic, t, msg in cap:
            if not topic.endswith("/points"):
                continue
            name = topic.split("/")[2]
            c, E = calib.get(name), self.cameras.get((t, f"camera/{name}"))
            if c is None or E is None:  # a log without calibration: perception without the roll refinement
                out.append(CameraFrame(name, points_from_msg(msg), np.eye(3), np.eye(4), 0, 0))
            else:
                out.append(CameraFrame(name, points_from_msg(msg), np.reshape(c["K"], (3, 3)), E, int(c["width"]),
                                       int(c["height"])))
        return out

    def forces(self) -> dict[str, float]:
        return {}

    def solve_ik(self, wrist: np.ndarray, seed: np.ndarray | None = None) -> np.ndarray | None:
        return np.zeros(len(self.arm_limits.names))

    def move_arm(self, arm_q, duration) -> None:
        raise LogError("replay: motions are not replayed (perceive-only run)")

    move_hand = move_arm

    def wait(self, seconds: float) -> None:
        self.time += seconds

    def stop(self) -> None:
        """Nothing moves in a replay."""
