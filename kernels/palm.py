"""Palm-contact term of power grasps (issue 15): the palm patch's point nearest the object is pulled onto its surface.

Per grasp ``b`` with ``palm_grasp_in[b] ≠ 0``: ``gap = min_i SDF_grid(contact_points[b, palm_index[i]])`` (the palm
gap [m], trilinear grid SDF of the grasp's object), energy ``weight · max(gap − target, 0)``, added to ``total``.
The nearest point is a search (unrecorded, no gradient); the energy kernel is recorded and differentiable w.r.t. the
contact points through the grid SDF. Grasps with ``palm_grasp_in[b] = 0`` add nothing and get gap 0.
"""

from __future__ import annotations

import warp as wp
from adfg_warp.kernels.sdf import grid_sdf_sample


@wp.kernel(enable_backward=False)
def palm_nearest_kernel(
    # Model:
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    palm_index: wp.array(dtype=wp.int32),
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    contact_points_in: wp.array2d(dtype=wp.vec3),
    palm_grasp_in: wp.array(dtype=wp.int32),
    # Data out:
    nearest_out: wp.array(dtype=wp.int32),
):
    """Index (into the contact points) of the palm-patch point with the smallest grid SDF; dim ``[B]``. Ties: the
    first in ``palm_index`` order."""
    b = wp.tid()
    best = palm_index[0]
    if palm_grasp_in[b] != 0:
        o = grasp_object_in[b]
        base = o * sdf_res * sdf_res * sdf_res
        best_d = float(1.0e30)
        for i in range(palm_index.shape[0]):
            k = palm_index[i]
            d = grid_sdf_sample(sdf_values, base, sdf_res, sdf_origin[o], sdf_cell[o], contact_points_in[b, k])
            if d < best_d:
                best_d = d
                best = k
    nearest_out[b] = best


@wp.kernel
def palm_gap_energy_kernel(
    # Model:
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # In:
    weight: float,
    target: float,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    contact_points_in: wp.array2d(dtype=wp.vec3),
    palm_grasp_in: wp.array(dtype=wp.int32),
    nearest_in: wp.array(dtype=wp.int32),
    # Data out:
    gap_out: wp.array(dtype=float),
    total_out: wp.array(dtype=float),
):
    """Palm gap [m] into ``gap_out`` and ``weight · max(gap − target, 0)`` added to ``total_out``; dim ``[B]``."""
    b = wp.tid()
    if palm_grasp_in[b] != 0:
        o = grasp_object_in[b]
        base = o * sdf_res * sdf_res * sdf_res
        d = grid_sdf_sample(sdf_values, base, sdf_res, sdf_origin[o], sdf_cell[o], contact_points_in[b, nearest_in[b]])
        gap_out[b] = d
        wp.atomic_add(total_out, b, weight * wp.max(d - target, 0.0))
