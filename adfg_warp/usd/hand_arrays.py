"""``HandArrays``: the host (NumPy float64) hand arrays of the USD converter and the validator, derived from the
hand's one host form, and forward kinematics on them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from adfg_warp.errors import HandSpecError
from adfg_warp.hands.model import HandModel, build_host_arrays, link_joint_names
from adfg_warp.hands.spec import HandSpec
from adfg_warp.kernels.enums import JointType
from adfg_warp.rotations import quat_from_axis_angle, tf_mul


@dataclass(frozen=True)
class HandArrays:
    """The hand-model arrays the converter and the validator need, float64 / int32 NumPy, derived from the hand's one
    host form (``HandModel.host``, :func:`~adfg_warp.hands.model.build_host_arrays`).

    Field names and meanings follow ``HandModel``; transforms are ``[p(3), q(4)]`` with quaternions in
    ``(x, y, z, w)`` order, in metres.
    """

    name: str
    """Hand name, a valid USD identifier (e.g. ``"shadow"``)."""
    link_names: tuple[str, ...]
    """Link names in topological order, length ``link_count``."""
    joint_names: tuple[str, ...]
    """Name of the joint that moves each link (``""`` for the root), length ``link_count``."""
    dof_names: tuple[str, ...]
    """Independent joint names, length ``dof_count``."""
    link_parent: np.ndarray
    """Parent link index, shape [L], int32 (−1 for the root)."""
    link_X_parent: np.ndarray
    """Joint origin in the parent link frame, shape [L, 7] (p [m], q xyzw)."""
    link_joint_axis: np.ndarray
    """Joint axis in the joint frame, shape [L, 3] (unit)."""
    link_joint_type: np.ndarray
    """:class:`~adfg_warp.kernels.enums.JointType` per link, shape [L], int32."""
    link_dof: np.ndarray
    """Index into the dof vector, shape [L], int32 (−1 when fixed)."""
    link_mimic_scale: np.ndarray
    """angle = scale · q[dof] + offset, shape [L]."""
    link_mimic_offset: np.ndarray
    """Mimic offset [rad], shape [L]."""
    joint_lower: np.ndarray
    """Lower limit per dof [rad], shape [D]."""
    joint_upper: np.ndarray
    """Upper limit per dof [rad], shape [D]."""
    prim_link: np.ndarray
    """Link of each collision primitive, shape [C], int32."""
    prim_type: np.ndarray
    """:class:`~adfg_warp.kernels.enums.PrimType` per primitive, shape [C], int32."""
    prim_X_link: np.ndarray
    """Primitive frame in its link frame, shape [C, 7]."""
    prim_size: np.ndarray
    """SPHERE (r, 0, 0), CAPSULE (r, half_height, 0) along local z, BOX half extents [m], shape [C, 3]."""
    flexion_dof: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Inward-flexion sign per dof (+1 / −1 closes the hand, 0 = not a flexion joint), shape [D] (may be empty)."""

    @property
    def link_count(self) -> int:
        return len(self.link_names)

    @property
    def dof_count(self) -> int:
        return len(self.dof_names)

    def is_mimic(self, link: int) -> bool:
        """True when the joint of ``link`` follows its dof with a scale or offset other than (1, 0) or when
        another link with a lower index already owns the same dof."""
        dof = int(self.link_dof[link])
        if dof < 0:
            return False
        owner = self.dof_owner(dof)
        return owner != link

    def dof_owner(self, dof: int) -> int:
        """The link whose joint *is* dof ``dof`` (scale 1, offset 0; first such link)."""
        candidates = [l for l in range(self.link_count) if int(self.link_dof[l]) == dof]
        for l in candidates:
            if abs(self.link_mimic_scale[l] - 1.0) < 1e-12 and abs(self.link_mimic_offset[l]) < 1e-12:
                return l
        if not candidates:
            raise HandSpecError(f"hand {self.name!r}: dof {dof} ({self.dof_names[dof]}) is moved by no link")
        return candidates[0]

    def validate(self) -> None:
        """Raise :class:`HandSpecError` when shapes or indices are inconsistent."""
        L, D, C = self.link_count, self.dof_count, len(self.prim_link)
        checks = {
            "joint_names": (len(self.joint_names), L),
            "link_parent": (self.link_parent.shape, (L,)),
            "link_X_parent": (self.link_X_parent.shape, (L, 7)),
            "link_joint_axis": (self.link_joint_axis.shape, (L, 3)),
            "link_joint_type": (self.link_joint_type.shape, (L,)),
            "link_dof": (self.link_dof.shape, (L,)),
            "joint_lower": (self.joint_lower.shape, (D,)),
            "joint_upper": (self.joint_upper.shape, (D,)),
            "prim_type": (self.prim_type.shape, (C,)),
            "prim_X_link": (self.prim_X_link.shape, (C, 7)),
            "prim_size": (self.prim_size.shape, (C, 3)),
        }
        for name, (got, want) in checks.items():
            if got != want:
                raise HandSpecError(f"hand {self.name!r}: {name} has shape {got}, expected {want}")
        for l in range(L):
            parent = int(self.link_parent[l])
            if l == 0 and parent != -1:
                raise HandSpecError(f"hand {self.name!r}: link 0 ({self.link_names[0]}) must be the root (parent −1)")
            if l > 0 and not 0 <= parent < l:
                raise HandSpecError(
                    f"hand {self.name!r}: link {self.link_names[l]} has parent {parent}; links must be in "
                    "topological order (parent before child)")
        if np.any(self.link_joint_type == JointType.PRISMATIC):
            raise HandSpecError(f"hand {self.name!r}: prismatic joints are not supported by the USD converter yet")


def hand_arrays_from_host(name: str, link_names, joint_names, dof_names, host: dict[str, np.ndarray]) -> HandArrays:
    """:class:`HandArrays` of a hand's host form ``host`` (:func:`~adfg_warp.hands.model.build_host_arrays`), its
    link, per-link joint and dof names."""
    return HandArrays(
        name=name, link_names=tuple(link_names), joint_names=tuple(joint_names), dof_names=tuple(dof_names),
        link_parent=host["link_parent"].astype(np.int32), link_X_parent=host["link_X_parent"].astype(np.float64),
        link_joint_axis=host["link_joint_axis"].astype(np.float64),
        link_joint_type=host["link_joint_type"].astype(np.int32), link_dof=host["link_dof"].astype(np.int32),
        link_mimic_scale=host["link_mimic_scale"].astype(np.float64),
        link_mimic_offset=host["link_mimic_offset"].astype(np.float64),
        joint_lower=host["joint_lower"].astype(np.float64), joint_upper=host["joint_upper"].astype(np.float64),
        prim_link=host["prim_link"].astype(np.int32), prim_type=host["prim_type"].astype(np.int32),
        prim_X_link=host["prim_X_link"].astype(np.float64).reshape(-1, 7),
        prim_size=host["prim_size"].astype(np.float64).reshape(-1, 3),
        flexion_dof=np.asarray(host["dof_flex_sign"], dtype=np.float64),
    )


def hand_arrays_from_model(model: HandModel) -> HandArrays:
    """:class:`HandArrays` of a built :class:`~adfg_warp.hands.model.HandModel` (from its ``host`` copy)."""
    return hand_arrays_from_host(model.spec.name, model.link_names, model.link_joint_names, model.dof_names,
                                 model.host)


def hand_arrays_from_spec(spec: HandSpec) -> HandArrays:
    """:class:`HandArrays` of a spec through the host form ``HandModel.from_spec`` puts on the device (so the USD,
    the FK kernel and the validator agree); one surface point is sampled, as the arrays here need none."""
    return hand_arrays_from_host(spec.name, spec.link_names, link_joint_names(spec), spec.dof_names,
                                 build_host_arrays(spec, point_count=1))


def hand_link_poses(hand: HandArrays, dof_q: np.ndarray | None = None) -> np.ndarray:
    """Forward kinematics on the host: link frames in the root frame, shape [L, 7], for dof angles ``dof_q`` [D]
    (zeros when ``None``). Mimic joints follow ``scale · q + offset``."""
    q = np.zeros(hand.dof_count) if dof_q is None else np.asarray(dof_q, dtype=np.float64)
    poses = np.zeros((hand.link_count, 7))
    poses[0] = hand.link_X_parent[0]
    for l in range(1, hand.link_count):
        X = tf_mul(poses[int(hand.link_parent[l])], hand.link_X_parent[l])
        if int(hand.link_joint_type[l]) == JointType.REVOLUTE:
            angle = hand.link_mimic_scale[l] * q[int(hand.link_dof[l])] + hand.link_mimic_offset[l]
            X = tf_mul(X, np.concatenate([np.zeros(3), quat_from_axis_angle(hand.link_joint_axis[l], angle)]))
        poses[l] = X
    return poses
