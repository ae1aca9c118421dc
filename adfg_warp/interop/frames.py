"""A hand's conversion to another tool's hand model (its ``interop:`` section) and what both exports share: the
grasps and objects read from a dataset, the three poses per grasp, the object files they reference.

Our wrist pose is the pose of the hand's root link (e.g. Shadow's palm) in the object's canonical frame at the
grasp's scale. A tool's 7-D pose is the pose of *its* root frame, in which our root sits at ``(root_xyz, R_r)``::

    R_tool = R_wrist · R_rᵀ,   p_tool = p_wrist − R_tool · root_xyz        (to_tool)
    R_wrist = R_tool · R_r,    p_wrist = p_tool + R_tool · root_xyz        (from_tool)

Joints: the tool's ``k``-th joint is ``sign · angle(ours)``, ``sign = −1`` for the joints in ``flip``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from adfg_warp.errors import DatasetError
from adfg_warp.hands.spec import HandSpec, Interop, load_hand_spec, spec_from_attrs
from adfg_warp.rotations import quat_to_matrix

GRASP_FIELDS = ("q", "object_index", "scale_index", "scale_factor", "wrist_translation", "wrist_quat", "joint_angles",
                "accepted", "d_g", "d_f", "d_ip", "d_sp", "validated", "valid_success", "valid_func_success")
"""The ``/grasps`` fields the exports read."""
RESULT_KEYS = ("d_g", "d_f", "d_ip", "d_sp", "validated", "valid_success", "valid_func_success")
"""Per-grasp metrics and six-axis results the exports carry (``adfg_<key>`` in DexGraspBench files)."""
OBJECT_FILE = "adfg_object.npz"
"""Beside each exported object: the stored mesh, face labels and ``/objects`` row, for an exact import."""


def conversion(spec: HandSpec, fmt: str) -> Interop:
    """The hand's ``interop.<fmt>`` section; a hand without one is written in its own root frame and joint names."""
    for conv in spec.interop:
        if conv.format == fmt:
            return conv
    movable = tuple((j.name, j.name) for j in spec.joints if j.movable)
    return Interop(fmt, spec.name, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), movable)


def dataset_spec(attrs: dict, path: str | Path, hand: str | Path | None = None) -> HandSpec:
    """The dataset's stored hand spec with the ``interop:`` section of ``hand`` (a hand name or YAML path; it must
    have the same kinematics), else of the packaged hand of the stored name when it has the same kinematics
    (the stored spec does not carry the section), else none (the hand's own frame and joint names)."""
    stored = spec_from_attrs(attrs, path)
    if hand is not None:
        given = load_hand_spec(hand)
        if not _same_kinematics(given, stored):
            raise DatasetError(f"--hand {hand}: its joints differ from the hand {stored.name!r} of {path}; give the "
                               "YAML the dataset was synthesized with")
        return replace(stored, interop=given.interop)
    if stored.interop:
        return stored
    try:
        packaged = load_hand_spec(stored.name)
    except Exception:  # noqa: BLE001  (a hand from a user YAML: its own frame and names)
        return stored
    if not _same_kinematics(packaged, stored):
        return stored
    return replace(stored, interop=packaged.interop)


def _same_kinematics(a: HandSpec, b: HandSpec) -> bool:
    def names(s: HandSpec) -> list:
        return [(j.name, j.parent, j.child, j.type) for j in s.joints]

    if names(a) != names(b):
        return False
    numbers = [np.allclose([*j.xyz, *j.quat, *j.axis], [*k.xyz, *k.quat, *k.axis], atol=1e-9)
               for j, k in zip(a.joints, b.joints)]
    return all(numbers)


def _signs(conv: Interop) -> np.ndarray:
    return np.array([-1.0 if ours in conv.flip else 1.0 for _, ours in conv.joints])


def _root_rotation(conv: Interop) -> np.ndarray:
    return quat_to_matrix(np.asarray(conv.root_quat, np.float64)[None])[0]


def to_tool(conv: Interop, joint_names: list[str], translation: np.ndarray, rotation: np.ndarray,
            angles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Our wrist ``translation [B, 3]``, ``rotation [B, 3, 3]`` and ``angles [B, J]`` (order ``joint_names``) →
    the tool's root position [B, 3], root rotation [B, 3, 3] and joints [B, K] in its order."""
    index = {n: i for i, n in enumerate(joint_names)}
    missing = [ours for _, ours in conv.joints if ours not in index]
    if missing:
        raise DatasetError(f"interop.{conv.format}: joints {missing} are not in the dataset's joint_names")
    rot = np.asarray(rotation, np.float64) @ _root_rotation(conv).T
    pos = np.asarray(translation, np.float64) - rot @ np.asarray(conv.root_xyz, np.float64)
    cols = [index[ours] for _, ours in conv.joints]
    return pos, rot, np.asarray(angles, np.float64)[:, cols] * _signs(conv)


def from_tool(conv: Interop, joint_names: list[str], position: np.ndarray, rotation: np.ndarray,
              joints: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`to_tool`: our wrist translation, rotation and ``angles [B, J]`` (order ``joint_names``)."""
    mapped = {ours: k for k, (_, ours) in enumerate(conv.joints)}
    missing = [n for n in joint_names if n not in mapped]
    if missing:
        raise DatasetError(f"interop.{conv.format}: the tool's hand has no joint for our {missing}")
    rot = np.asarray(rotation, np.float64)
    wrist_rot = rot @ _root_rotation(conv)
    wrist_pos = np.asarray(position, np.float64) + rot @ np.asarray(conv.root_xyz, np.float64)
    tool = np.asarray(joints, np.float64) * _signs(conv)
    return wrist_pos, wrist_rot, tool[:, [mapped[n] for n in joint_names]]


def mesh_digest(vertices: np.ndarray, faces: np.ndarray) -> str:
    """Content hash of a mesh (decides whether an exported object folder is up to date)."""
    h = hashlib.sha256()
    for a in (np.ascontiguousarray(vertices, np.float64), np.ascontiguousarray(faces, np.int64)):
        h.update(a.tobytes())
    return h.hexdigest()[:32]


def write_object_record(path: Path, objects: dict, index: int, vertices: np.ndarray, faces: np.ndarray,
                        labels: np.ndarray) -> None:
    """``OBJECT_FILE``: the stored mesh, its face labels and the object's ``/objects`` row (for the importer)."""
    row = {k: objects[k][index] for k in ("name", "category", "source", "seed", "file_hash", "extent", "scale_sizes",
                                          "raw_to_canonical")}
    np.savez(path, vertices=np.asarray(vertices), faces=np.asarray(faces), face_labels=np.asarray(labels),
             meta=json.dumps({k: (v.tolist() if isinstance(v, np.ndarray) else
                                  v.item() if isinstance(v, np.generic) else v) for k, v in row.items()}))


@dataclass
class Selection:
    """The grasps an export writes and what it needs of the dataset."""

    spec: HandSpec
    joint_names: list[str]
    rows: np.ndarray
    grasps: dict
    objects: dict
    store: object

    @classmethod
    def read(cls, path: str | Path, *, accepted_only: bool, hand: str | Path | None = None) -> Selection:
        from adfg_warp.dataset.store import GraspStore

        store = GraspStore.open(path)
        attrs = store.attrs()
        spec = dataset_spec(attrs, path, hand)
        g = store.read_grasps(list(GRASP_FIELDS))
        keep = g["accepted"].astype(bool) if accepted_only else np.ones(len(g["accepted"]), bool)
        return cls(spec, list(attrs["joint_names"]), np.flatnonzero(keep), g, store.read_objects(), store)

    def results(self, row: int) -> dict:
        """The grasp's metrics and validation results as plain Python values."""
        return {k: (bool(self.grasps[k][row]) if self.grasps[k].dtype == bool else float(self.grasps[k][row]))
                for k in RESULT_KEYS}
