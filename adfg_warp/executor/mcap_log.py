"""The executor's MCAP run log: Foxglove's own message schemas (JSON encoding, ``jsonschema`` schemas), chunked so
that a run killed mid-way leaves a file readable up to its last written chunk, and a reader that accepts such files.

Channels (docs/executor.md says which Foxglove panel shows which):

=========================  ==========================  ==================================================
topic                      schema                      what
=========================  ==========================  ==================================================
``/camera/<view>/points``  ``foxglove.PointCloud``     one depth view, world frame (x, y, z float32)
``/camera/<view>/calib``   ``foxglove.CameraCalibration`` its intrinsics (frame ``camera/<view>`` on ``/tf``)
``/tf``                    ``foxglove.FrameTransforms`` every arm link, the wrist, the true object pose, cameras
``/scene``                 ``foxglove.SceneUpdate``    table, supports, object model at the ICP pose, grasp candidates
``/supports``              ``adfg_warp.Supports``      support boxes of a trial (x, y, top, half sizes, yaw)
``/joint_states``          ``adfg_warp.JointState``    measured arm + hand joint positions [rad]
``/joint_commands``        ``adfg_warp.JointState``    commanded arm + hand joint positions [rad]
``/perception/icp``        ``adfg_warp.IcpResult``     estimated pose, fitness, residual, per-trial
``/forces``                ``adfg_warp.ForceReading``  force sensor readings [N]
``/log``                   ``foxglove.Log``            phase events, refusals and the outcome
``/outcome``               ``adfg_warp.TrialOutcome``  SR / SR_func verdict of one trial
=========================  ==========================  ==================================================

Run metadata (config, git revision, grasp source and its hash) is MCAP metadata named ``run``.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from adfg_warp.errors import AdfgError


class LogError(AdfgError):
    """An MCAP run log cannot be written or read."""


# --- Foxglove schemas (field names, types and enum values as Foxglove documents them) ----------------------------

def _obj(props: dict[str, Any], title: str | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object", "properties": props}
    if title:
        out["title"] = title
    return out


_NUM = {"type": "number"}
_INT = {"type": "integer"}
_STR = {"type": "string"}
_TIME = _obj({"sec": _INT, "nsec": _INT})
_VEC3 = _obj({"x": _NUM, "y": _NUM, "z": _NUM})
_QUAT = _obj({"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM})
_POSE = _obj({"position": _VEC3, "orientation": _QUAT})
_COLOR = _obj({"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM})
_FRAME_TRANSFORM = _obj({"timestamp": _TIME, "parent_frame_id": _STR, "child_frame_id": _STR,
                         "translation": _VEC3, "rotation": _QUAT}, "foxglove.FrameTransform")
_CUBE = _obj({"pose": _POSE, "size": _VEC3, "color": _COLOR})
_SPHERE = _obj({"pose": _POSE, "size": _VEC3, "color": _COLOR})
_TRIANGLES = _obj({"pose": _POSE, "points": {"type": "array", "items": _VEC3}, "color": _COLOR,
                   "colors": {"type": "array", "items": _COLOR}, "indices": {"type": "array", "items": _INT}})
_ENTITY = _obj({"timestamp": _TIME, "frame_id": _STR, "id": _STR, "lifetime": _TIME,
                "frame_locked": {"type": "boolean"},
                "metadata": {"type": "array", "items": _obj({"key": _STR, "value": _STR})},
                "cubes": {"type": "array", "items": _CUBE}, "spheres": {"type": "array", "items": _SPHERE},
                "triangles": {"type": "array", "items": _TRIANGLES}})

FOXGLOVE_SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.FrameTransforms": _obj({"transforms": {"type": "array", "items": _FRAME_TRANSFORM}},
                                     "foxglove.FrameTransforms"),
    "foxglove.PointCloud": _obj({
        "timestamp": _TIME, "frame_id": _STR, "pose": _POSE, "point_stride": _INT,
        "fields": {"type": "array", "items": _obj({"name": _STR, "offset": _INT, "type": _INT})},
        "data": {"type": "string", "contentEncoding": "base64"}}, "foxglove.PointCloud"),
    "foxglove.CameraCalibration": _obj({
        "timestamp": _TIME, "frame_id": _STR, "width": _INT, "height": _INT, "distortion_model": _STR,
        **{k: {"type": "array", "items": _NUM} for k in ("D", "K", "R", "P")}}, "foxglove.CameraCalibration"),
    "foxglove.SceneUpdate": _obj({
        "deletions": {"type": "array", "items": _obj({"timestamp": _TIME, "type": _INT, "id": _STR})},
        "entities": {"type": "array", "items": _ENTITY}}, "foxglove.SceneUpdate"),
    "foxglove.Log": _obj({"timestamp": _TIME, "level": _INT, "message": _STR, "name": _STR, "file": _STR,
                          "line": _INT}, "foxglove.Log"),
    "adfg_warp.JointState": _obj({"timestamp": _TIME, "name": {"type": "array", "items": _STR},
                                  "position": {"type": "array", "items": _NUM},
                                  "velocity": {"type": "array", "items": _NUM}}, "adfg_warp.JointState"),
    "adfg_warp.IcpResult": _obj({"timestamp": _TIME, "trial": _INT, "pose": _POSE, "fitness": _NUM,
                                 "residual": _NUM, "points": _INT, "starts": _INT, "roll_score": _NUM,
                                 "roll_score_icp": _NUM}, "adfg_warp.IcpResult"),
    "adfg_warp.ForceReading": _obj({"timestamp": _TIME, "name": {"type": "array", "items": _STR},
                                    "force": {"type": "array", "items": _NUM}}, "adfg_warp.ForceReading"),
    "adfg_warp.Supports": _obj({"timestamp": _TIME, "trial": _INT,
                                "boxes": {"type": "array", "items": {"type": "array", "items": _NUM}}},
                               "adfg_warp.Supports"),
    "adfg_warp.TrialOutcome": _obj({"timestamp": _TIME, "trial": _INT, "success": {"type": "boolean"},
                                    "func_success": {"type": "boolean"}, "reason": _STR, "func_force": _NUM,
                                    "perception_s": _NUM, "icp_s": _NUM, "selection_s": _NUM},
                                   "adfg_warp.TrialOutcome"),
}

LOG_LEVEL = {"debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}
"""``foxglove.Log`` level values."""
FLOAT32 = 7
"""``foxglove.NumericType.FLOAT32``."""


def stamp(t: float) -> dict[str, int]:
    """Seconds → Foxglove ``Time`` ``{sec, nsec}``."""
    ns = int(round(float(t) * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def pose_msg(T: np.ndarray) -> dict[str, Any]:
    """4×4 pose → Foxglove ``Pose``."""
    from adfg_warp.rotations import matrix_to_quat

    q = matrix_to_quat(np.asarray(T[:3, :3], np.float64))
    p = T[:3, 3]
    return {"position": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
            "orientation": {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}}


def pose_from_msg(msg: dict[str, Any]) -> np.ndarray:
    """Foxglove ``Pose`` → 4×4 pose."""
    from adfg_warp.rotations import quat_to_matrix

    p, q = msg["position"], msg["orientation"]
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(np.array([q["x"], q["y"], q["z"], q["w"]], np.float64))
    T[:3, 3] = [p["x"], p["y"], p["z"]]
    return T


def point_cloud_msg(t: float, points: np.ndarray, frame_id: str = "world") -> dict[str, Any]:
    """``foxglove.PointCloud`` of ``points [N, 3]`` (float32 x, y, z, stride 12) in ``frame_id``."""
    data = np.ascontiguousarray(points, dtype="<f4").tobytes()
    return {"timestamp": stamp(t), "frame_id": frame_id, "pose": pose_msg(np.eye(4)), "point_stride": 12,
            "fields": [{"name": n, "offset": 4 * i, "type": FLOAT32} for i, n in enumerate("xyz")],
            "data": base64.b64encode(data).decode("ascii")}


def points_from_msg(msg: dict[str, Any]) -> np.ndarray:
    """``foxglove.PointCloud`` written by :func:`point_cloud_msg` → ``[N, 3]`` float32."""
    if msg.get("point_stride") != 12:
        raise LogError(f"point cloud with stride {msg.get('point_stride')}; expected 12 (x, y, z float32)")
    return np.frombuffer(base64.b64decode(msg["data"]), dtype="<f4").reshape(-1, 3).copy()


def calibration_msg(t: float, frame_id: str, K: np.ndarray, width: int, height: int) -> dict[str, Any]:
    """``foxglove.CameraCalibration`` of an undistorted pinhole camera (``plumb_bob`` with zero coefficients)."""
    K = np.asarray(K, np.float64)
    P = np.concatenate([K, np.zeros((3, 1))], axis=1)
    return {"timestamp": stamp(t), "frame_id": frame_id, "width": int(width), "height": int(height),
            "distortion_model": "plumb_bob", "D": [0.0] * 5, "K": K.reshape(-1).tolist(),
            "R": np.eye(3).reshape(-1).tolist(), "P": P.reshape(-1).tolist()}


def frame_transform(t: float, parent: str, child: str, T: np.ndarray) -> dict[str, Any]:
    """One ``foxglove.FrameTransform``."""
    pose = pose_msg(T)
    return {"timestamp": stamp(t), "parent_frame_id": parent, "child_frame_id": child,
            "translation": pose["position"], "rotation": pose["orientation"]}


class RunLog:
    """Writes one run's MCAP file. ``flush()`` ends the chunk in progress and writes it through to the OS (the
    pipeline flushes after every phase), so a killed process leaves every earlier phase readable."""

    def __init__(self, path: str | Path, *, chunk_size: int = 1 << 20):
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        try:
            self._file = open(self.path, "wb")
        except OSError as exc:
            raise LogError(f"{self.path}: cannot write the run log ({exc.strerror}); choose another --log "
                           "path") from None
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.LZ4)
        self._writer.start(profile="", library="adfg-warp")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self.closed = False

    def _channel(self, topic: str, schema: str) -> int:
        if topic not in self._channels:
            if schema not in self._schemas:
                self._schemas[schema] = self._writer.register_schema(
                    name=schema, encoding="jsonschema", data=json.dumps(FOXGLOVE_SCHEMAS[schema]).encode())
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=self._schemas[schema])
        return self._channels[topic]

    def write(self, topic: str, schema: str, t: float, msg: dict[str, Any]) -> None:
        """One message at time ``t`` [s] (log and publish time)."""
        if self.closed:
            raise LogError(f"{self.path}: write after close")
        ns = int(round(float(t) * 1e9))
        self._writer.add_message(channel_id=self._channel(topic, schema), log_time=ns, publish_time=ns,
                                 data=json.dumps(msg, separators=(",", ":")).encode())
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def log(self, t: float, level: str, message: str, name: str = "executor") -> None:
        """A ``foxglove.Log`` line on ``/log``."""
        self.write("/log", "foxglove.Log", t, {"timestamp": stamp(t), "level": LOG_LEVEL[level], "message": message,
                                               "name": name, "file": "", "line": 0})

    def metadata(self, name: str, data: dict[str, Any]) -> None:
        """MCAP metadata record; values that are not strings are stored as JSON."""
        self._writer.add_metadata(name, {k: v if isinstance(v, str) else json.dumps(v, sort_keys=True, default=str)
                                         for k, v in data.items()})

    def flush(self) -> None:
        self._writer.flush()

    def close(self) -> None:
        """Write the summary and close the file (idempotent)."""
        if self.closed:
            return
        self._writer.finish()
        self._file.close()
        self.closed = True


@dataclass
class LogContents:
    """What a run log holds (:func:`read_log`)."""

    schemas: dict[str, str] = field(default_factory=dict)
    """Topic → schema name."""
    encodings: dict[str, tuple[str, str]] = field(default_factory=dict)
    """Topic → (message encoding, schema encoding)."""
    messages: list[tuple[str, int, dict]] = field(default_factory=list)
    """(topic, log time [ns], decoded message) in file order."""
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    """Metadata name → key/value strings."""
    complete: bool = False
    """The file ends with its footer (the run closed its log)."""

    def topic(self, name: str) -> list[dict]:
        return [m for t, _, m in self.messages if t == name]

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for t, _, _ in self.messages:
            out[t] = out.get(t, 0) + 1
        return out


def read_log(path: str | Path) -> LogContents:
    """Every record of a run log read with the ``mcap`` stream reader, in order; a file cut off mid-record (a killed
    run) yields what precedes the cut, with ``complete`` False."""
    from mcap.records import Channel, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such run log")
    out = LogContents()
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    s = schemas.get(record.schema_id)
                    out.schemas[record.topic] = s.name if s else ""
                    out.encodings[record.topic] = (record.message_encoding, s.encoding if s else "")
                elif isinstance(record, Message):
                    ch = channels[record.channel_id]
                    out.messages.append((ch.topic, record.log_time, json.loads(record.data)))
                elif isinstance(record, Metadata):
                    out.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Footer):
                    out.complete = True
        except Exception as exc:  # a truncated tail: keep what was read before it
            if not out.schemas and not out.messages:
                raise LogError(f"{path}: not an MCAP run log ({exc.__class__.__name__}: {exc})") from None
    return out


def summary(path: str | Path) -> dict[str, Any]:
    """What ``adfg-warp log summary`` prints: channels with schema and count, run metadata, per-trial outcomes."""
    log = read_log(path)
    counts = log.counts()
    outcomes = log.topic("/outcome")
    run = log.metadata.get("run", {})
    return {
        "path": str(path), "complete": log.complete,
        "channels": {t: {"schema": log.schemas[t], "count": counts.get(t, 0)} for t in sorted(log.schemas)},
        "metadata": {k: run[k] for k in sorted(run) if k != "config"},
        "trials": len(outcomes),
        "sr": float(np.mean([o["success"] for o in outcomes])) if outcomes else None,
        "sr_func": float(np.mean([o["func_success"] for o in outcomes])) if outcomes else None,
        "outcomes": [{k: o[k] for k in ("trial", "success", "func_success", "reason")} for o in outcomes],
        "perception": perception_errors(log),
        "refusals": [m["message"] for m in log.topic("/log") if m["message"].startswith("refused")],
    }


def perception_errors(log: LogContents) -> list[dict[str, Any]]:
    """Per ``/perception/icp`` message: fitness, residual and, where the last ``/tf`` before it holds the true
    object pose (``object_true``, simulation), the estimate's error: translation [mm], rotation [deg]."""
    from adfg_warp.executor.perception import pose_error

    out, true = [], None
    for topic, _, msg in log.messages:
        if topic == "/tf":
            for tr in msg["transforms"]:
                if tr["child_frame_id"] == "object_true":
                    true = pose_from_msg({"position": tr["translation"], "orientation": tr["rotation"]})
        elif topic == "/perception/icp":
            row = {"trial": msg["trial"], "fitness": msg["fitness"], "residual": msg["residual"]}
            if true is not None:
                dt, dr = pose_error(pose_from_msg(msg["pose"]), true)
                row.update(error_mm=round(1000 * dt, 3), error_deg=round(dr, 3))
            out.append(row)
    return out
