"""Forward kinematics kernels: grasp parameters → link transforms → world-space link-attached point sets.

Layout of ``q`` (docs/conventions.md): ``[grasp_count, 9 + dof]`` = translation (3), 6-D rotation columns (6), joint
angles. Each launch reads its inputs and writes its outputs only (no read-after-write inside one launch), so the tape
adjoint is exact.

The generated adjoints of these kernels accumulate with float atomics: every point's gradient into its link's
transform (hundreds of threads on each link's seven floats) and every link's into the grasp's wrist pose and joint
angles (one thread per link). On a GPU the colliding atomics serialise and the sum's order, hence its last bits,
changes from run to run. So the FK backward is hand-scheduled instead, with no atomics and a fixed summation order:
:func:`fk_points_adjoint` gathers a link's points per (grasp, link); :func:`fk_link_transforms` reads ``q`` through a
per-link row (a stride-0 view of ``q``), so its generated adjoint writes each (grasp, link)'s gradient to its own row,
which :func:`fk_q_adjoint_sum` adds up in link order.
"""

from __future__ import annotations

import warp as wp

from .rotation import joint_motion, rot6d_to_quat

FK_CHAIN_MAX = 16
"""Upper bound on the number of joints between the root and any link (the link kernel unrolls this many steps)."""

Q_JOINT_START = 9
"""Column of the first joint angle in ``q`` (3 translation + 6 rotation; fixed by the grasp parameter layout)."""


@wp.func
def root_transform(q_rows: wp.array3d(dtype=float), g: int, l: int) -> wp.transform:
    """Wrist (root link) transform of grasp ``g`` from its parameters ``q_rows[g, l, 0:9]``."""
    p = wp.vec3(q_rows[g, l, 0], q_rows[g, l, 1], q_rows[g, l, 2])
    a = wp.vec3(q_rows[g, l, 3], q_rows[g, l, 4], q_rows[g, l, 5])
    b = wp.vec3(q_rows[g, l, 6], q_rows[g, l, 7], q_rows[g, l, 8])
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
    q_rows_in: wp.array3d(dtype=float),
    # Data out:
    link_q_out: wp.array2d(dtype=wp.transform),
):
    """One thread per (grasp, link): compose the joints on the root→link chain.

    ``q_rows_in [B, L, 9 + dof]`` is ``q`` seen once per link: a stride-0 view of ``q [B, 9 + dof]``
    (``adfg_warp.hands.fk.per_link_rows``) for the forward, so thread (g, l) reads row ``q[g]``. Launched as an
    adjoint with a real ``[B, L, 9 + dof]`` buffer as the adjoint of ``q_rows_in``, each thread writes its gradient to
    its own row (no contention) and :func:`fk_q_adjoint_sum` reduces the rows in link order.

    ``chain_*`` have shape ``[link_count, D]`` with ``D <= FK_CHAIN_MAX`` (the hand's deepest chain); step ``k`` of
    link ``l`` is the k-th joint below the root on the path to ``l`` (``chain_X`` = joint origin in its parent link
    frame), padded with identity/fixed entries (``chain_dof = -1``, scale 0). ``link_q_out`` has shape
    ``[grasp_count, link_count]``. The loop is unrolled to ``FK_CHAIN_MAX`` steps and masked by ``D`` (exact adjoint,
    no dynamic-loop state; masked steps cost one comparison).
    """
    g, l = wp.tid()
    X = root_transform(q_rows_in, g, l)
    steps = chain_dof.shape[1]
    for k in range(wp.static(FK_CHAIN_MAX)):
        if k < steps:
            dof = chain_dof[l, k]
            column = Q_JOINT_START + wp.max(dof, 0)
            angle = chain_scale[l, k] * q_rows_in[g, l, column] + chain_offset[l, k]
            motion = joint_motion(chain_type[l, k], chain_axis[l, k], angle)
            X = wp.transform_multiply(X, wp.transform_multiply(chain_X[l, k], motion))
    link_q_out[g, l] = X


@wp.kernel(enable_backward=False)
def fk_q_adjoint_sum(
    # Data in:
    adj_q_rows_in: wp.array3d(dtype=float),
    # Data out (accumulated):
    adj_q_out: wp.array2d(dtype=float),
):
    """``adj_q[g, c] += Σ_l adj_q_rows[g, l, c]``, links in order; one thread per (grasp, column)."""
    g, c = wp.tid()
    total = float(0.0)
    for l in range(adj_q_rows_in.shape[1]):
        total += adj_q_rows_in[g, l, c]
    adj_q_out[g, c] = adj_q_out[g, c] + total


@wp.kernel
def fk_points(
    # Model:
    point_link: wp.array(dtype=int),
    point_local: wp.array(dtype=wp.vec3),
    # Data in:
    link_q_in: wp.array2d(dtype=wp.transform),
    # Data out:
    points_out: wp.array2d(dtype=wp.vec3),
):
    """World positions ``[grasp_count, P]`` of link-attached points (``point_local`` in the link frame [m])."""
    g, i = wp.tid()
    X = link_q_in[g, point_link[i]]
    points_out[g, i] = wp.transform_point(X, point_local[i])


@wp.kernel
def fk_points_normals(
    # Model:
    point_link: wp.array(dtype=int),
    point_local: wp.array(dtype=wp.vec3),
    point_normal: wp.array(dtype=wp.vec3),
    # Data in:
    link_q_in: wp.array2d(dtype=wp.transform),
    # Data out:
    points_out: wp.array2d(dtype=wp.vec3),
    normals_out: wp.array2d(dtype=wp.vec3),
):
    """World positions and rotated unit normals ``[grasp_count, P]`` of link-attached points."""
    g, i = wp.tid()
    X = link_q_in[g, point_link[i]]
    points_out[g, i] = wp.transform_point(X, point_local[i])
    normals_out[g, i] = wp.transform_vector(X, point_normal[i])


@wp.kernel(enable_backward=False)
def fk_points_adjoint(
    # Model:
    point_order: wp.array(dtype=int),
    link_start: wp.array(dtype=int),
    point_local: wp.array(dtype=wp.vec3),
    point_normal: wp.array(dtype=wp.vec3),
    # Data in:
    link_q_in: wp.array2d(dtype=wp.transform),
    adj_points_in: wp.array2d(dtype=wp.vec3),
    adj_normals_in: wp.array2d(dtype=wp.vec3),
    # In:
    with_normals: int,
    # Data out (accumulated):
    adj_link_q_out: wp.array2d(dtype=wp.transform),
):
    """Adjoint of :func:`fk_points` (``with_normals = 0``) or :func:`fk_points_normals` (``1``), one thread per
    (grasp, link), no atomics: ``adj_link_q_out[g, l] +=`` the gradient of ``E = Σ_i a_i·(R x_i + t) + b_i·(R n_i)``
    over the link's points ``i`` (``point_order[link_start[l]:link_start[l + 1]]``), with ``a``/``b`` the point/normal
    adjoints.

    Warp rotates by a quaternion ``(v, w)`` as ``R x = (2w² − 1) x + 2w v × x + 2 v (v·x)``, so with
    ``S = Σ a·x``, ``C = Σ x × a`` and ``M = Σ a xᵀ`` (normals added alike)
    ``E = (2w² − 1) S + 2w v·C + 2 vᵀMv + t·Σa``:
    ``∂E/∂t = Σa``, ``∂E/∂v = 2w C + 2 (M + Mᵀ) v``, ``∂E/∂w = 4w S + 2 v·C`` — the exact derivative of the forward
    formula (unit or not), matching the generated adjoint up to rounding.
    """
    g, l = wp.tid()
    sum_a = wp.vec3(0.0)
    S = float(0.0)
    C = wp.vec3(0.0)
    M = wp.mat33(0.0)
    for k in range(link_start[l], link_start[l + 1]):
        i = point_order[k]
        a = adj_points_in[g, i]
        x = point_local[i]
        sum_a += a
        S += wp.dot(a, x)
        C += wp.cross(x, a)
        M += wp.outer(a, x)
        if with_normals:
            b = adj_normals_in[g, i]
            n = point_normal[i]
            S += wp.dot(b, n)
            C += wp.cross(n, b)
            M += wp.outer(b, n)
    X = link_q_in[g, l]
    r = wp.transform_get_rotation(X)
    v = wp.vec3(r[0], r[1], r[2])
    w = r[3]
    dv = 2.0 * w * C + 2.0 * ((M + wp.transpose(M)) * v)
    dw = 4.0 * w * S + 2.0 * wp.dot(v, C)
    old = adj_link_q_out[g, l]
    p_old = wp.transform_get_translation(old)
    r_old = wp.transform_get_rotation(old)
    adj_link_q_out[g, l] = wp.transform(p_old + sum_a, wp.quat(r_old[0] + dv[0], r_old[1] + dv[1], r_old[2] + dv[2],
                                                          r_old[3] + dw))
