"""The unculled hand-primitive and self-penetration kernels: the reference the culled production kernels of
``adfg_warp.kernels.primitives`` must match bit for bit (tests/kernels/test_kern_primitives.py)."""

from __future__ import annotations

import warp as wp
from adfg_warp.kernels.primitives import cell_coord, prim_bound_radius, prim_sdf


@wp.kernel
def hand_part_penetration_kernel(
    # Model (object):
    points: wp.array(dtype=wp.vec3),
    cell_origin: wp.array(dtype=wp.vec3),
    cell_size: wp.array(dtype=float),
    cell_res: int,
    cell_offsets: wp.array(dtype=wp.int32),
    cell_points: wp.array(dtype=wp.int32),
    # Model (hand):
    prim_link: wp.array(dtype=wp.int32),
    prim_type: wp.array(dtype=wp.int32),
    prim_X_link: wp.array(dtype=wp.transform),
    prim_size: wp.array(dtype=wp.vec3),
    # Data in:
    grasp_object: wp.array(dtype=wp.int32),
    link_X_world: wp.array2d(dtype=wp.transform),
    # Data out:
    partial_out: wp.array2d(dtype=float),
    depth_out: wp.array2d(dtype=float),
):
    """Σ over object surface points of ``−min(SDF_prim(x), 0)`` for each (grasp, primitive); dim ``[B, C]``.

    Culling: only the object's point-grid cells overlapped by the primitive's bounding sphere are visited (exact:
    a point outside the bounding sphere has SDF > 0). ``depth_out[b, c]`` is the deepest point's depth [m] (metric,
    index search then one differentiable read).
    """
    b, c = wp.tid()
    o = grasp_object[b]
    X = link_X_world[b, prim_link[c]] * prim_X_link[c]
    X_inv = wp.transform_inverse(X)
    ptype = prim_type[c]
    size = prim_size[c]
    radius = prim_bound_radius(ptype, size)
    center = wp.transform_get_translation(X)
    lo = cell_origin[o]
    h = cell_size[o]
    i0 = cell_coord(center[0] - radius, lo[0], h, cell_res)
    i1 = cell_coord(center[0] + radius, lo[0], h, cell_res)
    j0 = cell_coord(center[1] - radius, lo[1], h, cell_res)
    j1 = cell_coord(center[1] + radius, lo[1], h, cell_res)
    k0 = cell_coord(center[2] - radius, lo[2], h, cell_res)
    k1 = cell_coord(center[2] + radius, lo[2], h, cell_res)
    cell_base = o * cell_res * cell_res * cell_res
    acc = float(0.0)
    deepest = int(-1)
    deepest_d = float(0.0)
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            for k in range(k0, k1 + 1):
                cid = cell_base + (i * cell_res + j) * cell_res + k
                for s in range(cell_offsets[cid], cell_offsets[cid + 1]):
                    n = cell_points[s]
                    d = prim_sdf(ptype, size, wp.transform_point(X_inv, points[n]))
                    if d < 0.0:
                        acc += -d
                        if d < deepest_d:
                            deepest_d = d
                            deepest = n
    partial_out[b, c] = acc
    depth = float(0.0)
    if deepest >= 0:
        depth = -prim_sdf(ptype, size, wp.transform_point(X_inv, points[deepest]))
    depth_out[b, c] = depth


@wp.kernel
def self_penetration_kernel(
    # Model (hand):
    prim_link: wp.array(dtype=wp.int32),
    prim_type: wp.array(dtype=wp.int32),
    prim_X_link: wp.array(dtype=wp.transform),
    prim_size: wp.array(dtype=wp.vec3),
    sp_pair: wp.array(dtype=wp.vec2i),
    link_point_offsets: wp.array(dtype=wp.int32),
    link_point_index: wp.array(dtype=wp.int32),
    # Data in:
    link_X_world: wp.array2d(dtype=wp.transform),
    surface_points: wp.array2d(dtype=wp.vec3),
    surface_points_scan: wp.array2d(dtype=wp.vec3),
    # Data out:
    partial_out: wp.array2d(dtype=float),
    depth_out: wp.array2d(dtype=float),
):
    """Self-penetration of one (primitive, other link) pair ``sp_pair[s] = (c, l)``: dim ``[B, S]``.

    ``partial_out[b, s] = Σ_{x ∈ surface points of link l} −min(SDF_c(x), 0)`` and ``depth_out[b, s]`` the
    deepest point's depth [m]; surface points are world-space ``[B, P]``, grouped per link by the CSR
    ``link_point_offsets [L+1]`` / ``link_point_index [P]``. ``surface_points_scan`` is the same data as
    ``surface_points`` without a gradient buffer (a ``wp.array`` alias of its memory, ``requires_grad=False``).
    """
    b, s = wp.tid()
    pair = sp_pair[s]
    c = pair[0]
    link = pair[1]
    X = link_X_world[b, prim_link[c]] * prim_X_link[c]
    X_inv = wp.transform_inverse(X)
    ptype = prim_type[c]
    size = prim_size[c]
    acc = float(0.0)
    deepest = int(-1)
    deepest_d = float(0.0)
    for t in range(link_point_offsets[link], link_point_offsets[link + 1]):
        n = link_point_index[t]
        # The scan reads the gradient-free alias: only penetrating points read ``surface_points`` again, so the
        # adjoint does one atomic add per penetrating point instead of one per point and pair.
        d_scan = prim_sdf(ptype, size, wp.transform_point(X_inv, surface_points_scan[b, n]))
        if d_scan < 0.0:
            d = prim_sdf(ptype, size, wp.transform_point(X_inv, surface_points[b, n]))
            acc += -d
            if d < deepest_d:
                deepest_d = d
                deepest = n
    partial_out[b, s] = acc
    depth = float(0.0)
    if deepest >= 0:
        depth = -prim_sdf(ptype, size, wp.transform_point(X_inv, surface_points[b, deepest]))
    depth_out[b, s] = depth
