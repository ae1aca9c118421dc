"""Rotation helpers shared by kernels: the 6-D rotation representation and joint motions (``@wp.func`` only)."""

from __future__ import annotations

import warp as wp

from .enums import JointType

JOINT_REVOLUTE = wp.constant(int(JointType.REVOLUTE))
JOINT_PRISMATIC = wp.constant(int(JointType.PRISMATIC))


@wp.func
def rot6d_to_matrix(a: wp.vec3, b: wp.vec3) -> wp.mat33:
    """Gram–Schmidt decode of the 6-D representation: columns ``e1 = a/|a|``, ``e2 ⟂ e1`` from ``b``,
    ``e3 = e1 × e2``."""
    e1 = wp.normalize(a)
    e2 = wp.normalize(b - wp.dot(e1, b) * e1)
    e3 = wp.cross(e1, e2)
    return wp.matrix_from_cols(e1, e2, e3)


@wp.func
def rot6d_to_quat(a: wp.vec3, b: wp.vec3) -> wp.quat:
    """Quaternion ``(x, y, z, w)`` of the rotation decoded from the 6-D representation (see :func:`rot6d_to_matrix`)."""
    return wp.quat_from_matrix(rot6d_to_matrix(a, b))


@wp.func
def joint_motion(joint_type: int, axis: wp.vec3, angle: float) -> wp.transform:
    """Transform of a joint at displacement ``angle`` [rad or m], in the joint frame.

    ``joint_type`` (:class:`~.enums.JointType`): FIXED (identity), REVOLUTE (rotation about ``axis``), PRISMATIC
    (translation along ``axis``).
    Written without branches so that the adjoint is the same code path for every joint type.
    """
    is_revolute = float(joint_type == JOINT_REVOLUTE)
    is_prismatic = float(joint_type == JOINT_PRISMATIC)
    rotation = wp.quat_from_axis_angle(axis, angle * is_revolute)
    translation = axis * (angle * is_prismatic)
    return wp.transform(translation, rotation)
