"""Forward kinematics kernels: grasp parameters → link transforms → world-space link-attached point sets.

Layout of ``q`` (docs/conventions.md): ``[grasp_count, 9 + dof]`` = translation (3), 6-D rotation columns (6), joint
angles. Each launch reads its inputs and writes its outputs only (no read-after-write inside one launch), so the tape
adjoint is exact.
"""

from __future__ import annotations

import warp as wp

from .rotation import joint_motion, rot6d_to_quat

FK_CHAIN_MAX = 16
"""Upper bound on the number of joints between the root and any link (the link kernel unrolls this many steps)."""

Q_JOINT_START = 9
"""Column of the first joint angle in ``q`` (3 translation + 6 rotation; fixed by the grasp parameter layout)."""


@wp.func
def root_transform(q: wp.array2d(dtype=float), g: int) -> wp.transform:
    """Wrist (root link) transform of grasp ``g`` from ``q[g, 0:9]``."""
    p = wp.vec3(q[g, 0], q[g, 1], q[g, 2])
    a = wp.vec3(q[g, 3], q[g, 4], q[g, 5])
    b = wp.vec3(q[g, 6], q[g, 7], q[g, 8])
    return wp.transform(p, rot6d_to_quat(a, b))


@wp.kernel
def fk_link_transforms(
    # Model:
    chain_X: wp.array2d(dtype=wp.transform),
    chain_type: wp.array2d(dtype=int),
    chain_axis: wp.array2d(dtype=wp.vec3),
    chain_dof: wp.array2d(dtype=int),
    chain_scale: wp.array2d(dtype=float),
    chain_offset: wp.array2d(dtype=float),
    # Data in:
    q: wp.array2d(dtype=float),
    # Data out:
    link_q_out: wp.array2d(dtype=wp.transform),
):
    """One thread per (grasp, link): compose the joints on the root→link chain.

    ``chain_*`` have shape ``[link_count, D]`` with ``D <= FK_CHAIN_MAX`` (the hand's deepest chain); step ``k`` of
    link ``l`` is the k-th joint below the root on the path to ``l`` (``chain_X`` = joint origin in its parent link
    frame), padded with identity/fixed entries (``chain_dof = -1``, scale 0). ``link_q_out`` has shape
    ``[grasp_count, link_count]``. The loop is unrolled to ``FK_CHAIN_MAX`` steps and masked by ``D`` (exact adjoint,
    no dynamic-loop state; masked steps cost one comparison).
    """
    g, l = wp.tid()
    X = root_transform(q, g)
    steps = chain_dof.shape[1]
    for k in range(wp.static(FK_CHAIN_MAX)):
        if k < steps:
            dof = chain_dof[l, k]
            column = Q_JOINT_START + wp.max(dof, 0)
            angle = chain_scale[l, k] * q[g, column] + chain_offset[l, k]
            motion = joint_motion(chain_type[l, k], chain_axis[l, k], angle)
            X = wp.transform_multiply(X, wp.transform_multiply(chain_X[l, k], motion))
    link_q_out[g, l] = X


@wp.kernel
def fk_points(
    # Model:
    point_link: wp.array(dtype=int),
    point_local: wp.array(dtype=wp.vec3),
    # Data in:
    link_q: wp.array2d(dtype=wp.transform),
    # Data out:
    points_out: wp.array2d(dtype=wp.vec3),
):
    """World positions ``[grasp_count, P]`` of link-attached points (``point_local`` in the link frame [m])."""
    g, i = wp.tid()
    X = link_q[g, point_link[i]]
    points_out[g, i] = wp.transform_point(X, point_local[i])


@wp.kernel
def fk_points_normals(
    # Model:
    point_link: wp.array(dtype=int),
    point_local: wp.array(dtype=wp.vec3),
    point_normal: wp.array(dtype=wp.vec3),
    # Data in:
    link_q: wp.array2d(dtype=wp.transform),
    # Data out:
    points_out: wp.array2d(dtype=wp.vec3),
    normals_out: wp.array2d(dtype=wp.vec3),
):
    """World positions and rotated unit normals ``[grasp_count, P]`` of link-attached points."""
    g, i = wp.tid()
    X = link_q[g, point_link[i]]
    points_out[g, i] = wp.transform_point(X, point_local[i])
    normals_out[g, i] = wp.transform_vector(X, point_normal[i])
