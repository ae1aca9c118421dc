"""Opposition contact (issue 15): the contact candidates on one link per grasp (its *patch*: the palm for a power
grasp, the partner finger's pad for a pinch) — the patch point nearest the object is pulled onto its surface.

Per grasp ``b`` with ``weight_in[b] ≠ 0``: ``gap = min over k with contact_link[k] = patch_link_in[b] of
SDF_grid(contact_points[b, k])`` (trilinear grid SDF of the grasp's object) [m]; energy ``weight_in[b] ·
max(gap − target, 0)``, added to ``total``. The nearest point is a search (unrecorded, no gradient); the energy
kernel is recorded and differentiable w.r.t. the contact points through the grid SDF. Grasps with weight 0, or
whose patch link has no contact candidate, add nothing and get gap 0 and nearest −1.
"""

from __future__ import annotations

import warp as wp
from adfg_warp.kernels.sdf import grid_sdf_sample


@wp.kernel(enable_backward=False)
def patch_nearest_kernel(
    # Model:
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    contact_link: wp.array(dtype=wp.int32),
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    contact_points_in: wp.array2d(dtype=wp.vec3),
    patch_link_in: wp.array(dtype=wp.int32),
    weight_in: wp.array(dtype=float),
    # Data out:
    nearest_out: wp.array(dtype=wp.int32),
):
    """Index of the grasp's patch point with the smallest grid SDF (−1: none or weight 0); dim ``[B]``. Ties: the
    lowest index."""
    b = wp.tid()
    best = int(-1)
    if weight_in[b] != 0.0:
        o = grasp_object_in[b]
        base = o * sdf_res * sdf_res * sdf_res
        best_d = float(1.0e30)
        for k in range(contact_link.shape[0]):
            if contact_link[k] == patch_link_in[b]:
                d = grid_sdf_sample(sdf_values, base, sdf_res, sdf_origin[o], sdf_cell[o], contact_points_in[b, k])
                if d < best_d:
                    best_d = d
                    best = k
    nearest_out[b] = best


@wp.kernel
def patch_gap_energy_kernel(
    # Model:
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # In:
    target: float,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    contact_points_in: wp.array2d(dtype=wp.vec3),
    weight_in: wp.array(dtype=float),
    nearest_in: wp.array(dtype=wp.int32),
    # Data out:
    gap_out: wp.array(dtype=float),
    total_out: wp.array(dtype=float),
):
    """Patch gap [m] into ``gap_out`` (0 where off) and ``weight · max(gap − target, 0)`` added to ``total_out``;
    dim ``[B]``. ``gap_out`` is a diagnostic: the gradient flows through ``total_out``."""
    b = wp.tid()
    k = nearest_in[b]
    if k >= 0:
        o = grasp_object_in[b]
        base = o * sdf_res * sdf_res * sdf_res
        d = grid_sdf_sample(sdf_values, base, sdf_res, sdf_origin[o], sdf_cell[o], contact_points_in[b, k])
        gap_out[b] = d
        wp.atomic_add(total_out, b, weight_in[b] * wp.max(d - target, 0.0))
    else:
        gap_out[b] = 0.0
