"""Hand collision primitives: analytic SDFs (sphere, capsule, box) and the penetration kernels that use them.

Primitive conventions (docs/conventions.md): ``prim_type`` codes of :class:`~.enums.PrimType`; ``prim_size`` SPHERE
``(radius, 0, 0)``, CAPSULE ``(radius, half_height, 0)`` along the primitive's local z, BOX half extents. The world
pose of primitive ``c`` in grasp ``b`` is ``link_X_world[b, prim_link[c]] * prim_X_link[c]``.
"""

from __future__ import annotations

import warp as wp

from .enums import PrimType

PRIM_SPHERE = wp.constant(int(PrimType.SPHERE))
PRIM_CAPSULE = wp.constant(int(PrimType.CAPSULE))
PRIM_BOX = wp.constant(int(PrimType.BOX))


@wp.func
def sdf_sphere(p: wp.vec3, size: wp.vec3) -> float:
    """Signed distance [m] of ``p`` (primitive frame) to a sphere of radius ``size[0]``."""
    return wp.length(p) - size[0]


@wp.func
def sdf_capsule(p: wp.vec3, size: wp.vec3) -> float:
    """Signed distance [m] to a capsule: radius ``size[0]``, segment z ∈ [−size[1], size[1]]."""
    z = wp.min(wp.max(p[2], -size[1]), size[1])
    return wp.length(p - wp.vec3(0.0, 0.0, z)) - size[0]


@wp.func
def sdf_box(p: wp.vec3, size: wp.vec3) -> float:
    """Signed distance [m] to a box with half extents ``size``."""
    q = wp.vec3(wp.abs(p[0]) - size[0], wp.abs(p[1]) - size[1], wp.abs(p[2]) - size[2])
    outside = wp.vec3(wp.max(q[0], 0.0), wp.max(q[1], 0.0), wp.max(q[2], 0.0))
    inside = wp.min(wp.max(q[0], wp.max(q[1], q[2])), 0.0)
    return wp.length(outside) + inside


@wp.func
def prim_sdf(prim_type: int, size: wp.vec3, p: wp.vec3) -> float:
    """Signed distance [m] of ``p`` (primitive frame) to a primitive of the given type."""
    if prim_type == PRIM_SPHERE:
        return sdf_sphere(p, size)
    if prim_type == PRIM_CAPSULE:
        return sdf_capsule(p, size)
    return sdf_box(p, size)


@wp.func
def prim_bound_radius(prim_type: int, size: wp.vec3) -> float:
    """Radius [m] of a sphere about the primitive origin that contains the whole primitive."""
    if prim_type == PRIM_SPHERE:
        return size[0]
    if prim_type == PRIM_CAPSULE:
        return size[0] + size[1]
    return wp.length(size)


@wp.func
def prim_world_half_extent(prim_type: int, size: wp.vec3, X: wp.transform) -> wp.vec3:
    """Half extents [m] of the world axis-aligned box about the primitive origin that contains the primitive at
    pose ``X`` (tighter than :func:`prim_bound_radius` for boxes and tilted capsules)."""
    if prim_type == PRIM_SPHERE:
        return wp.vec3(size[0], size[0], size[0])
    R = wp.quat_to_matrix(wp.transform_get_rotation(X))
    if prim_type == PRIM_CAPSULE:
        r = size[0]
        h = size[1]
        return wp.vec3(wp.abs(R[0, 2]) * h + r, wp.abs(R[1, 2]) * h + r, wp.abs(R[2, 2]) * h + r)
    return wp.vec3(
        wp.abs(R[0, 0]) * size[0] + wp.abs(R[0, 1]) * size[1] + wp.abs(R[0, 2]) * size[2],
        wp.abs(R[1, 0]) * size[0] + wp.abs(R[1, 1]) * size[1] + wp.abs(R[1, 2]) * size[2],
        wp.abs(R[2, 0]) * size[0] + wp.abs(R[2, 1]) * size[1] + wp.abs(R[2, 2]) * size[2],
    )


@wp.func
def cell_coord(x: float, lo: float, size: float, res: int) -> int:
    return wp.min(wp.max(int(wp.floor((x - lo) / size)), 0), res - 1)


@wp.func
def cell_of(p: wp.vec3, lo: wp.vec3, size: float, res: int) -> wp.vec3i:
    """Cell (i, j, k) of the culling grid holding ``p``, clamped to the grid."""
    return wp.vec3i(cell_coord(p[0], lo[0], size, res), cell_coord(p[1], lo[1], size, res),
                    cell_coord(p[2], lo[2], size, res))


@wp.func
def prim_cell_range(X: wp.transform, ptype: int, size: wp.vec3, lo: wp.vec3, cell: float, res: int):
    """First and last culling-grid cells ``(c0, c1)`` of the world box that holds primitive ``ptype`` at pose ``X``
    (:func:`prim_world_half_extent`): only object points in these cells can be inside the primitive."""
    half = prim_world_half_extent(ptype, size, X)
    center = wp.transform_get_translation(X)
    return cell_of(center - half, lo, cell, res), cell_of(center + half, lo, cell, res)


@wp.kernel
def prim_sdf_points_kernel(
    # Model (hand):
    prim_link: wp.array(dtype=wp.int32),
    prim_type: wp.array(dtype=wp.int32),
    prim_X_link: wp.array(dtype=wp.transform),
    prim_size: wp.array(dtype=wp.vec3),
    # Data in:
    link_X_world_in: wp.array2d(dtype=wp.transform),
    points_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    sdf_out: wp.array3d(dtype=float),
):
    """SDF [m] of every primitive at every point, ``sdf_out[b, n, c]``: dim ``[B, N, C]`` (testing / inspection)."""
    b, n, c = wp.tid()
    X = link_X_world_in[b, prim_link[c]] * prim_X_link[c]
    p = wp.transform_point(wp.transform_inverse(X), points_in[b, n])
    sdf_out[b, n, c] = prim_sdf(prim_type[c], prim_size[c], p)


@wp.kernel(enable_backward=False)
def link_point_bounds_kernel(
    # Model (hand):
    link_point_offsets: wp.array(dtype=wp.int32),
    link_point_index: wp.array(dtype=wp.int32),
    # Data in:
    surface_points_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    center_out: wp.array2d(dtype=wp.vec3),
    radius_out: wp.array2d(dtype=float),
):
    """World bounding sphere of each link's surface points: dim ``[B, L]``. Launch *unrecorded* (culling only).

    ``center_out[b, l]`` is the mean of the link's points, ``radius_out[b, l]`` the largest distance of one of them
    to it [m] (−1 for a link without surface points). Computed from the points themselves, so it bounds them for any
    input (no assumption that the points are FK of fixed link-frame points).
    """
    b, link = wp.tid()
    t0 = link_point_offsets[link]
    t1 = link_point_offsets[link + 1]
    center = wp.vec3(0.0, 0.0, 0.0)
    for t in range(t0, t1):
        center += surface_points_in[b, link_point_index[t]]
    radius = float(-1.0)
    if t1 > t0:
        center = center / float(t1 - t0)
        r2 = float(0.0)
        for t in range(t0, t1):
            e = surface_points_in[b, link_point_index[t]] - center
            r2 = wp.max(r2, wp.dot(e, e))
        # a relative margin covers the rounding of the mean and of the distances
        radius = wp.sqrt(r2) * 1.0001 + 1.0e-7
    center_out[b, link] = center
    radius_out[b, link] = radius


@wp.kernel(enable_backward=False)
def self_penetration_scan_kernel(
    # Model (hand):
    prim_link: wp.array(dtype=wp.int32),
    prim_type: wp.array(dtype=wp.int32),
    prim_X_link: wp.array(dtype=wp.transform),
    prim_size: wp.array(dtype=wp.vec3),
    sp_pair: wp.array(dtype=wp.vec2i),
    link_point_offsets: wp.array(dtype=wp.int32),
    link_point_index: wp.array(dtype=wp.int32),
    # Data in:
    link_X_world_in: wp.array2d(dtype=wp.transform),
    surface_points_in: wp.array2d(dtype=wp.vec3),
    link_center_in: wp.array2d(dtype=wp.vec3),
    link_radius_in: wp.array2d(dtype=float),
    # Data out:
    active_out: wp.array2d(dtype=wp.int32),
):
    """Which pairs ``sp_pair[s] = (c, l)`` of grasp ``b`` have a surface point of link l inside primitive c: 1/0
    into ``active_out [B, S]``; dim ``[B, S]``. Launch *unrecorded*.

    Conservative culling first: when the link's point sphere (:func:`link_point_bounds_kernel`) misses the
    primitive's bounding sphere (:func:`prim_bound_radius` about its origin), no point can be inside (SDF > 0);
    otherwise the points are tested with the same SDF as the active kernel until one is inside.
    """
    b, s = wp.tid()
    pair = sp_pair[s]
    c = pair[0]
    link = pair[1]
    X = link_X_world_in[b, prim_link[c]] * prim_X_link[c]
    ptype = prim_type[c]
    size = prim_size[c]
    reach = link_radius_in[b, link] + prim_bound_radius(ptype, size)
    active = int(0)
    if link_radius_in[b, link] >= 0.0 and wp.length(link_center_in[b, link] - wp.transform_get_translation(X)) <= reach:
        X_inv = wp.transform_inverse(X)
        for t in range(link_point_offsets[link], link_point_offsets[link + 1]):
            if active == 0:
                if prim_sdf(ptype, size, wp.transform_point(X_inv, surface_points_in[b, link_point_index[t]])) < 0.0:
                    active = 1
    active_out[b, s] = active


@wp.kernel
def self_penetration_active_kernel(
    # Model (hand):
    prim_link: wp.array(dtype=wp.int32),
    prim_type: wp.array(dtype=wp.int32),
    prim_X_link: wp.array(dtype=wp.transform),
    prim_size: wp.array(dtype=wp.vec3),
    sp_pair: wp.array(dtype=wp.vec2i),
    link_point_offsets: wp.array(dtype=wp.int32),
    link_point_index: wp.array(dtype=wp.int32),
    # Data in:
    link_X_world_in: wp.array2d(dtype=wp.transform),
    surface_points_in: wp.array2d(dtype=wp.vec3),
    surface_points_scan_in: wp.array2d(dtype=wp.vec3),
    pair_active_in: wp.array2d(dtype=wp.int32),
    # Data out:
    partial_out: wp.array2d(dtype=float),
    depth_out: wp.array2d(dtype=float),
):
    """L_SP per (grasp, pair): Σ −SDF_c(x) over the points x of link l inside primitive c, for the pairs flagged by
    :func:`self_penetration_scan_kernel`.

    Unflagged pairs write 0 and do no work in the forward or the adjoint (their true value is 0: no point inside);
    flagged pairs run the unculled loop (``tests/kernels/reference_kernels.py``), so values and depths are identical.
    Most pairs of a grasp are unflagged, which is what makes the adjoint cheap (it replays the point loop of every pair
    it enters). Dim ``[B, S]``.
    """
    b, s = wp.tid()
    acc = float(0.0)
    depth = float(0.0)
    if pair_active_in[b, s] != 0:
        pair = sp_pair[s]
        c = pair[0]
        link = pair[1]
        X = link_X_world_in[b, prim_link[c]] * prim_X_link[c]
        X_inv = wp.transform_inverse(X)
        ptype = prim_type[c]
        size = prim_size[c]
        deepest = int(-1)
        deepest_d = float(0.0)
        for t in range(link_point_offsets[link], link_point_offsets[link + 1]):
            n = link_point_index[t]
            d_scan = prim_sdf(ptype, size, wp.transform_point(X_inv, surface_points_scan_in[b, n]))
            if d_scan < 0.0:
                d = prim_sdf(ptype, size, wp.transform_point(X_inv, surface_points_in[b, n]))
                acc += -d
                if d < deepest_d:
                    deepest_d = d
                    deepest = n
        if deepest >= 0:
            depth = -prim_sdf(ptype, size, wp.transform_point(X_inv, surface_points_in[b, deepest]))
    partial_out[b, s] = acc
    depth_out[b, s] = depth


@wp.kernel(enable_backward=False)
def hand_part_penetration_scan_kernel(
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
    grasp_object_in: wp.array(dtype=wp.int32),
    link_X_world_in: wp.array2d(dtype=wp.transform),
    # Data out:
    active_out: wp.array2d(dtype=wp.int32),
):
    """1 where some object surface point lies inside primitive ``c`` of grasp ``b``, else 0: ``active_out [B, C]``;
    dim ``[B, C]``. Same cell culling and SDF as the active kernel. Launch *unrecorded*."""
    b, c = wp.tid()
    o = grasp_object_in[b]
    X = link_X_world_in[b, prim_link[c]] * prim_X_link[c]
    X_inv = wp.transform_inverse(X)
    ptype = prim_type[c]
    size = prim_size[c]
    c0, c1 = prim_cell_range(X, ptype, size, cell_origin[o], cell_size[o], cell_res)
    cell_base = o * cell_res * cell_res * cell_res
    active = int(0)
    for i in range(c0[0], c1[0] + 1):
        for j in range(c0[1], c1[1] + 1):
            for k in range(c0[2], c1[2] + 1):
                if active == 0:
                    cid = cell_base + (i * cell_res + j) * cell_res + k
                    for s in range(cell_offsets[cid], cell_offsets[cid + 1]):
                        if active == 0:
                            if prim_sdf(ptype, size, wp.transform_point(X_inv, points[cell_points[s]])) < 0.0:
                                active = 1
    active_out[b, c] = active


@wp.kernel
def hand_part_penetration_active_kernel(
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
    grasp_object_in: wp.array(dtype=wp.int32),
    link_X_world_in: wp.array2d(dtype=wp.transform),
    prim_active_in: wp.array2d(dtype=wp.int32),
    # Data out:
    partial_out: wp.array2d(dtype=float),
    depth_out: wp.array2d(dtype=float),
):
    """L_IP per (grasp, primitive): Σ −SDF_prim over the object points inside the primitive (``partial_out``) and the
    deepest one's depth (``depth_out``), for the rows flagged by :func:`hand_part_penetration_scan_kernel`; unflagged
    rows write 0 and cost nothing in the adjoint. Same values as the unculled loop over every object point
    (``tests/kernels/reference_kernels.py``). Dim ``[B, C]``."""
    b, c = wp.tid()
    acc = float(0.0)
    depth = float(0.0)
    if prim_active_in[b, c] != 0:
        o = grasp_object_in[b]
        X = link_X_world_in[b, prim_link[c]] * prim_X_link[c]
        X_inv = wp.transform_inverse(X)
        ptype = prim_type[c]
        size = prim_size[c]
        c0, c1 = prim_cell_range(X, ptype, size, cell_origin[o], cell_size[o], cell_res)
        cell_base = o * cell_res * cell_res * cell_res
        deepest = int(-1)
        deepest_d = float(0.0)
        for i in range(c0[0], c1[0] + 1):
            for j in range(c0[1], c1[1] + 1):
                for k in range(c0[2], c1[2] + 1):
                    cid = cell_base + (i * cell_res + j) * cell_res + k
                    for s in range(cell_offsets[cid], cell_offsets[cid + 1]):
                        n = cell_points[s]
                        d = prim_sdf(ptype, size, wp.transform_point(X_inv, points[n]))
                        if d < 0.0:
                            acc += -d
                            if d < deepest_d:
                                deepest_d = d
                                deepest = n
        if deepest >= 0:
            depth = -prim_sdf(ptype, size, wp.transform_point(X_inv, points[deepest]))
    partial_out[b, c] = acc
    depth_out[b, c] = depth
