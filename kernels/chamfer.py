"""Squared symmetric Chamfer distance between per-grasp hand anchor sets and per-object affordance point sets.

Anchors are world-space ``[B, A]``; they are split into ``F`` groups ("fingers") by the CSR ``finger_offsets
[F+1]`` (a single group ``[0, A]`` for the grasp anchors). Object sets are CSR ``set_offsets [O+1]`` /
``set_points [M]`` in the object frame (= world frame of the grasp). For grasp ``b`` and group ``f``:

    CD[b, f]    = mean_a min_y ‖a − y‖² + mean_y min_a ‖y − a‖²         [m²]
    d_h2o[b, f] = mean_a min_y ‖a − y‖        (hand → object, the d_F / d_G filter metric) [m]
    d_o2h[b, f] = mean_y min_a ‖y − a‖        (object → hand) [m]

Nearest neighbours are found by brute force in unrecorded search kernels that write indices; separate recorded
kernels read the indices and compute the distances (Warp's adjoint does not replay loop-carried values of a dynamic
loop, so a value computed *after* a search loop from the loop's result must live in its own kernel).
"""

from __future__ import annotations

import warp as wp


@wp.func
def safe_sqrt(x: float) -> float:
    """``sqrt(x)`` with value and gradient 0 at ``x ≤ 0`` (no NaN from a zero adjoint times an infinite one)."""
    if x > 0.0:
        return wp.sqrt(x)
    return 0.0


@wp.kernel
def nearest_set_point_kernel(
    # Model:
    set_offsets: wp.array(dtype=wp.int32),
    set_points: wp.array(dtype=wp.vec3),
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    anchors_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    index_out: wp.array2d(dtype=wp.int32),
):
    """Per anchor: index (into ``set_points``) of the nearest affordance point, −1 for an empty set; dim ``[B, A]``.

    A search, not differentiable: launch it unrecorded, then :func:`hand_to_object_kernel` reads the index.
    """
    b, a = wp.tid()
    o = grasp_object_in[b]
    x = anchors_in[b, a]
    best = int(-1)
    best_d2 = float(3.4e38)
    for j in range(set_offsets[o], set_offsets[o + 1]):
        d2 = wp.length_sq(x - set_points[j])
        if d2 < best_d2:
            best_d2 = d2
            best = j
    index_out[b, a] = best


@wp.kernel
def nearest_anchor_kernel(
    # Model:
    set_offsets: wp.array(dtype=wp.int32),
    set_points: wp.array(dtype=wp.vec3),
    finger_offsets: wp.array(dtype=wp.int32),
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    anchors_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    index_out: wp.array3d(dtype=wp.int32),
):
    """Per object affordance point ``j`` and group ``f``: the nearest anchor's index, −1 for padding slots beyond
    the object's set size or an empty group; dim ``[B, F, M_max]`` (unrecorded search)."""
    b, f, j = wp.tid()
    o = grasp_object_in[b]
    start = set_offsets[o]
    best = int(-1)
    if j < set_offsets[o + 1] - start:
        y = set_points[start + j]
        best_d2 = float(3.4e38)
        for a in range(finger_offsets[f], finger_offsets[f + 1]):
            d2 = wp.length_sq(anchors_in[b, a] - y)
            if d2 < best_d2:
                best_d2 = d2
                best = a
    index_out[b, f, j] = best


@wp.kernel
def hand_to_object_kernel(
    # Model:
    set_points: wp.array(dtype=wp.vec3),
    # Data in:
    anchors_in: wp.array2d(dtype=wp.vec3),
    nearest_in: wp.array2d(dtype=wp.int32),
    # Data out:
    sq_out: wp.array2d(dtype=float),
    dist_out: wp.array2d(dtype=float),
):
    """Per anchor: squared and plain distance to its nearest affordance point (differentiable); dim ``[B, A]``."""
    b, a = wp.tid()
    j = nearest_in[b, a]
    sq = float(0.0)
    if j >= 0:
        sq = wp.length_sq(anchors_in[b, a] - set_points[j])
    sq_out[b, a] = sq
    dist_out[b, a] = safe_sqrt(sq)


@wp.kernel
def object_to_hand_kernel(
    # Model:
    set_offsets: wp.array(dtype=wp.int32),
    set_points: wp.array(dtype=wp.vec3),
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    anchors_in: wp.array2d(dtype=wp.vec3),
    nearest_in: wp.array3d(dtype=wp.int32),
    # Data out:
    sq_out: wp.array3d(dtype=float),
    dist_out: wp.array3d(dtype=float),
):
    """Per object affordance point: distance to its nearest anchor of group ``f`` (0 in padding slots); dim
    ``[B, F, M_max]``."""
    b, f, j = wp.tid()
    a = nearest_in[b, f, j]
    sq = float(0.0)
    if a >= 0:
        sq = wp.length_sq(anchors_in[b, a] - set_points[set_offsets[grasp_object_in[b]] + j])
    sq_out[b, f, j] = sq
    dist_out[b, f, j] = safe_sqrt(sq)


@wp.kernel
def chamfer_reduce_kernel(
    # Model:
    set_offsets: wp.array(dtype=wp.int32),
    finger_offsets: wp.array(dtype=wp.int32),
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    h2o_sq_in: wp.array2d(dtype=float),
    h2o_dist_in: wp.array2d(dtype=float),
    o2h_sq_in: wp.array3d(dtype=float),
    o2h_dist_in: wp.array3d(dtype=float),
    # Data out:
    chamfer_out: wp.array2d(dtype=float),
    d_h2o_out: wp.array2d(dtype=float),
    d_o2h_out: wp.array2d(dtype=float),
):
    """Means per side → ``CD``, ``d_h2o``, ``d_o2h`` per (grasp, group); dim ``[B, F]``."""
    b, f = wp.tid()
    o = grasp_object_in[b]
    a0 = finger_offsets[f]
    a1 = finger_offsets[f + 1]
    m = set_offsets[o + 1] - set_offsets[o]
    s1 = float(0.0)
    t1 = float(0.0)
    for a in range(a0, a1):
        s1 += h2o_sq_in[b, a]
        t1 += h2o_dist_in[b, a]
    s2 = float(0.0)
    t2 = float(0.0)
    for j in range(m):
        s2 += o2h_sq_in[b, f, j]
        t2 += o2h_dist_in[b, f, j]
    inv_a = 1.0 / float(wp.max(a1 - a0, 1))
    inv_m = 1.0 / float(wp.max(m, 1))
    chamfer_out[b, f] = s1 * inv_a + s2 * inv_m
    d_h2o_out[b, f] = t1 * inv_a
    d_o2h_out[b, f] = t2 * inv_m


@wp.kernel
def select_group_energy_kernel(
    # Data in:
    chamfer_in: wp.array2d(dtype=float),
    grasp_group_in: wp.array(dtype=wp.int32),
    # In:
    weight: float,
    column: int,
    # Data out:
    value_out: wp.array(dtype=float),
    energy_out: wp.array2d(dtype=float),
):
    """``value_out[b] = chamfer_in[b, grasp_group_in[b]]``; ``energy_out[b, column] = weight · value_out[b]``;
    dim ``[B]``."""
    b = wp.tid()
    v = chamfer_in[b, grasp_group_in[b]]
    value_out[b] = v
    energy_out[b, column] = weight * v
