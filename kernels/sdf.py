"""Object signed distance: exact mesh queries (winding-number sign), the dense SDF grid and its trilinear sample.

Sign convention everywhere: negative inside the object, positive outside, in metres. The dense grid of object ``o``
has ``res`` samples per axis at ``origin[o] + cell[o] * (i, j, k)``, ``i, j, k = 0 … res − 1``, stored object-major
then x-major: ``values[o·res³ + (i·res + j)·res + k]`` (docs/conventions.md).
"""

from __future__ import annotations

import warp as wp


@wp.func
def mesh_sdf_exact(mesh_id: wp.uint64, p: wp.vec3, max_dist: float) -> float:
    """Exact signed distance [m] of ``p`` to a mesh; sign from the generalized winding number.

    Returns ``max_dist`` when no face lies within ``max_dist`` and the winding number says outside, ``-max_dist``
    when inside (cannot happen when ``max_dist`` exceeds the object's size).
    """
    q = wp.mesh_query_point_sign_winding_number(mesh_id, p, max_dist)
    sign = float(1.0)
    if q.sign < 0.0:
        sign = -1.0
    if q.result:
        closest = wp.mesh_eval_position(mesh_id, q.face, q.u, q.v)
        return sign * wp.length(p - closest)
    return sign * max_dist


@wp.func
def grid_sdf_sample(
    values: wp.array(dtype=float),
    base: int,
    res: int,
    origin: wp.vec3,
    cell: float,
    p: wp.vec3,
) -> float:
    """Trilinear sample [m] of one object's dense SDF grid at ``p`` (object frame); differentiable w.r.t. ``p``.

    ``base`` is the object's first value index (``o · res³``). Outside the grid box the value is the sample at the
    closest box point plus the distance to the box: continuous, finite, and (with padded bounds, where the boundary
    samples are positive) never below the distance-to-box lower bound of the true SDF.
    """
    side = cell * float(res - 1)
    lo = origin
    hi = origin + wp.vec3(side, side, side)
    pc = wp.vec3(
        wp.min(wp.max(p[0], lo[0]), hi[0]),
        wp.min(wp.max(p[1], lo[1]), hi[1]),
        wp.min(wp.max(p[2], lo[2]), hi[2]),
    )
    e = p - pc
    outside = float(0.0)
    e2 = wp.dot(e, e)
    if e2 > 0.0:
        outside = wp.sqrt(e2)
    g = (pc - origin) / cell
    i = wp.min(wp.max(int(wp.floor(g[0])), 0), res - 2)
    j = wp.min(wp.max(int(wp.floor(g[1])), 0), res - 2)
    k = wp.min(wp.max(int(wp.floor(g[2])), 0), res - 2)
    fx = g[0] - float(i)
    fy = g[1] - float(j)
    fz = g[2] - float(k)
    r2 = res * res
    c = base + (i * res + j) * res + k
    v000 = values[c]
    v001 = values[c + 1]
    v010 = values[c + res]
    v011 = values[c + res + 1]
    v100 = values[c + r2]
    v101 = values[c + r2 + 1]
    v110 = values[c + r2 + res]
    v111 = values[c + r2 + res + 1]
    v00 = v000 + (v001 - v000) * fz
    v01 = v010 + (v011 - v010) * fz
    v10 = v100 + (v101 - v100) * fz
    v11 = v110 + (v111 - v110) * fz
    v0 = v00 + (v01 - v00) * fy
    v1 = v10 + (v11 - v10) * fy
    return v0 + (v1 - v0) * fx + outside


@wp.kernel(enable_backward=False)
def build_grid_kernel(
    # In (one object per launch):
    mesh_id: wp.uint64,
    origin: wp.vec3,
    cell: float,
    res: int,
    base: int,
    max_dist: float,
    # Data out:
    values_out: wp.array(dtype=float),
):
    """Fill one object's SDF grid: launch dim ``(res, res, res)``; exact distance, winding-number sign."""
    i, j, k = wp.tid()
    p = origin + cell * wp.vec3(float(i), float(j), float(k))
    values_out[base + (i * res + j) * res + k] = mesh_sdf_exact(mesh_id, p, max_dist)


@wp.kernel(enable_backward=False)
def exact_sdf_points_kernel(
    # Model:
    mesh_id: wp.array(dtype=wp.uint64),
    # In:
    max_dist: float,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    points_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    sdf_out: wp.array2d(dtype=float),
    depth_out: wp.array2d(dtype=float),
):
    """Exact SDF [m] of hand points and their depth ``relu(−sdf)``: dim ``[grasp_count, P]``; world = object frame."""
    b, p = wp.tid()
    o = grasp_object_in[b]
    d = mesh_sdf_exact(mesh_id[o], points_in[b, p], max_dist)
    sdf_out[b, p] = d
    depth_out[b, p] = wp.max(-d, 0.0)


@wp.kernel
def grid_sdf_points_kernel(
    # Model:
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    points_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    sdf_out: wp.array2d(dtype=float),
):
    """Grid SDF [m] of hand points (trilinear): launch dim ``[grasp_count, P]``."""
    b, p = wp.tid()
    o = grasp_object_in[b]
    base = o * sdf_res * sdf_res * sdf_res
    sdf_out[b, p] = grid_sdf_sample(sdf_values, base, sdf_res, sdf_origin[o], sdf_cell[o], points_in[b, p])


@wp.kernel
def grid_penetration_kernel(
    # Model:
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    points_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    depth_out: wp.array2d(dtype=float),
):
    """Penetration depth ``relu(−sdf)`` [m] of each hand point in its grasp's object (grid SDF); dim ``[B, P]``."""
    b, p = wp.tid()
    o = grasp_object_in[b]
    base = o * sdf_res * sdf_res * sdf_res
    d = grid_sdf_sample(sdf_values, base, sdf_res, sdf_origin[o], sdf_cell[o], points_in[b, p])
    depth_out[b, p] = wp.max(-d, 0.0)


@wp.kernel(enable_backward=False)
def rigid_candidates_max_depth_kernel(
    # Model:
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # Data in:
    points_local_in: wp.array(dtype=wp.vec3),
    distances_in: wp.array(dtype=float),
    cand_object_in: wp.array(dtype=wp.int32),
    cand_rot_in: wp.array(dtype=wp.mat33),
    cand_origin_in: wp.array(dtype=wp.vec3),
    cand_dir_in: wp.array(dtype=wp.vec3),
    # Data out:
    depth_out: wp.array2d(dtype=float),
):
    """Max grid-SDF penetration depth [m] of a rigid point set along candidate rays (not differentiable: searches).

    Candidate ``c`` places ``points_local_in [P]`` by ``x = cand_rot_in[c] · p + cand_origin_in[c] +
    distances_in[s] · cand_dir_in[c]`` for every ``s`` of ``distances_in [S]``; ``depth_out [C, S]`` (zeroed by the
    caller) receives the max of ``−SDF`` over the points that are inside. Dim ``[C, P]``; each thread walks the ``S``
    distances."""
    c, i = wp.tid()
    o = cand_object_in[c]
    base = o * sdf_res * sdf_res * sdf_res
    x0 = cand_rot_in[c] * points_local_in[i] + cand_origin_in[c]
    for s in range(distances_in.shape[0]):
        x = x0 + distances_in[s] * cand_dir_in[c]
        d = grid_sdf_sample(sdf_values, base, sdf_res, sdf_origin[o], sdf_cell[o], x)
        if d < 0.0:
            wp.atomic_max(depth_out, c, s, -d)


@wp.func
def grid_sdf_gradient(
    values: wp.array(dtype=float),
    base: int,
    res: int,
    origin: wp.vec3,
    cell: float,
    p: wp.vec3,
    step: float,
) -> wp.vec3:
    """Central-difference gradient of :func:`grid_sdf_sample` at ``p`` with step ``step`` [m] (≈ outward normal
    direction, not normalized; ~1 away from the medial axis). Six samples; not meant for a recorded launch."""
    ex = wp.vec3(step, 0.0, 0.0)
    ey = wp.vec3(0.0, step, 0.0)
    ez = wp.vec3(0.0, 0.0, step)
    gx = (grid_sdf_sample(values, base, res, origin, cell, p + ex)
          - grid_sdf_sample(values, base, res, origin, cell, p - ex))
    gy = (grid_sdf_sample(values, base, res, origin, cell, p + ey)
          - grid_sdf_sample(values, base, res, origin, cell, p - ey))
    gz = (grid_sdf_sample(values, base, res, origin, cell, p + ez)
          - grid_sdf_sample(values, base, res, origin, cell, p - ez))
    return wp.vec3(gx, gy, gz) / (2.0 * step)


@wp.kernel(enable_backward=False)
def exact_depth_culled_kernel(
    # Model:
    mesh_id: wp.array(dtype=wp.uint64),
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # In:
    max_dist: float,
    cull_cells: float,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    points_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    depth_out: wp.array2d(dtype=float),
):
    """Exact penetration depth ``relu(−sdf)`` [m] of hand points, skipping the BVH query for points the grid places
    more than ``cull_cells`` cells outside (their depth is 0 for certain when the grid error is below that);
    dim ``[grasp_count, P]``."""
    b, p = wp.tid()
    o = grasp_object_in[b]
    x = points_in[b, p]
    g = grid_sdf_sample(sdf_values, o * sdf_res * sdf_res * sdf_res, sdf_res, sdf_origin[o], sdf_cell[o], x)
    depth = float(0.0)
    if g <= cull_cells * sdf_cell[o]:
        depth = wp.max(-mesh_sdf_exact(mesh_id[o], x, max_dist), 0.0)
    depth_out[b, p] = depth
