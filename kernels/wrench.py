"""Force closure ``‖G c‖₂`` and the contact-distance term at hand contact candidates.

For grasp ``b`` with contact candidates ``x_i`` (world = object frame, ``[B, K]``), ``c_i`` is the inward surface
normal at the nearest object surface point ``cp_i`` (from the SDF grid, :func:`contact_query_grid_kernel`, or the
exact BVH query, :func:`contact_query_mesh_kernel`; treated as a constant, i.e. no gradient flows
through the normal, as in the paper's friction-cone axes) and ``r_i = x_i − com[o]``:

    G c = Σ_i [c_i ; r_i × c_i]  (6-vector),     L_FC[b] = sqrt(‖G c‖² + eps²)      [N-ish units, as in the paper]
    L_contact[b] = mean_i ‖x_i − nearest surface point‖                          [m]

``eps`` keeps the norm differentiable at 0; pass 0 to get the plain norm.
"""

from __future__ import annotations

import warp as wp

from .sdf import grid_sdf_gradient, grid_sdf_sample


@wp.kernel(enable_backward=False)
def contact_query_mesh_kernel(
    # Model:
    mesh_id: wp.array(dtype=wp.uint64),
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # In:
    max_dist: float,
    min_dist: float,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    contacts_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    closest_out: wp.array2d(dtype=wp.vec3),
    normal_out: wp.array2d(dtype=wp.vec3),
):
    """Exact contact query (``contact_query: mesh``): per contact, the nearest mesh surface point (BVH) and the
    inward unit normal ``c_i``; dim ``[B, K]``. The SDF grid is read only to skip the winding-number evaluation
    where it already knows the sign (below), never for the point or the normal.

    ``c_i = −s · (x − cp)/‖x − cp‖`` (``s`` = inside/outside sign, +1 outside): the exact inward normal at ``cp`` for
    smooth surfaces and unique even when ``cp`` is on an edge or a vertex; within ``min_dist`` of the surface the
    inward face normal is used. No nearest face within ``max_dist``: ``cp = x``, ``c = 0``.

    The grid holds exact SDF values at its nodes, so its trilinear sample is within √3 cells of the true SDF;
    where ``|grid SDF| > 2 cells`` its sign is the winding-number sign and the nearest point comes from an unsigned
    BVH query (no winding-number evaluation); nearer the surface the winding-number query is used: the same
    results as a winding-number query everywhere, cheaper for contacts away from the surface. Launch *unrecorded*.
    """
    b, i = wp.tid()
    o = grasp_object_in[b]
    x = contacts_in[b, i]
    mid = mesh_id[o]
    cell = sdf_cell[o]
    g = grid_sdf_sample(sdf_values, o * sdf_res * sdf_res * sdf_res, sdf_res, sdf_origin[o], cell, x)
    found = bool(False)
    face = int(0)
    u = float(0.0)
    v = float(0.0)
    s = float(1.0)
    if wp.abs(g) > 2.0 * cell:
        q = wp.mesh_query_point_no_sign(mid, x, max_dist)
        found = q.result
        face = q.face
        u = q.u
        v = q.v
        if g < 0.0:
            s = -1.0
    else:
        qw = wp.mesh_query_point_sign_winding_number(mid, x, max_dist)
        found = qw.result
        face = qw.face
        u = qw.u
        v = qw.v
        if qw.sign < 0.0:
            s = -1.0
    n = wp.vec3(0.0, 0.0, 0.0)
    closest = x
    if found:
        closest = wp.mesh_eval_position(mid, face, u, v)
        e = x - closest
        d = wp.length(e)
        if d > min_dist:
            n = -s * e / d
        else:
            n = -wp.mesh_eval_face_normal(mid, face)
    closest_out[b, i] = closest
    normal_out[b, i] = n


@wp.kernel(enable_backward=False)
def contact_query_grid_kernel(
    # Model:
    mesh_id: wp.array(dtype=wp.uint64),
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # In:
    max_dist: float,
    min_dist: float,
    fd_cells: float,
    max_depth_cells: float,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    contacts_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    closest_out: wp.array2d(dtype=wp.vec3),
    normal_out: wp.array2d(dtype=wp.vec3),
):
    """Nearest surface point and inward unit normal of each contact from the dense SDF grid; dim ``[B, K]``.

    Inside the grid box: ``g = SDF_grid(x)``, ``n = normalize(∇SDF_grid(x))`` (central differences with a step of
    ``fd_cells`` cells), ``cp = x − g·n`` and ``c = −n`` (the inward normal; for ``x`` outside the object ``−n``
    points from ``x`` to ``cp``, as in :func:`contact_query_mesh_kernel`). Approximate: error measured in
    docs/kernels.md. Outside the grid box, deeper inside the object than ``max_depth_cells`` cells (near the medial
    axis the grid's closest point is unreliable), or where the grid gradient vanishes (``‖∇‖ < 0.1``, a ridge
    point), the exact :func:`contact_query_mesh_kernel` query is used. Launch *unrecorded*.
    """
    b, i = wp.tid()
    o = grasp_object_in[b]
    x = contacts_in[b, i]
    cell = sdf_cell[o]
    lo = sdf_origin[o]
    side = cell * float(sdf_res - 1)
    base = o * sdf_res * sdf_res * sdf_res
    exact = bool(True)
    n = wp.vec3(0.0, 0.0, 0.0)
    closest = x
    inside_box = x[0] >= lo[0] and x[1] >= lo[1] and x[2] >= lo[2]
    inside_box = inside_box and x[0] <= lo[0] + side and x[1] <= lo[1] + side and x[2] <= lo[2] + side
    if inside_box:
        g = grid_sdf_sample(sdf_values, base, sdf_res, lo, cell, x)
        grad = grid_sdf_gradient(sdf_values, base, sdf_res, lo, cell, x, fd_cells * cell)
        glen = wp.length(grad)
        if glen > 0.1 and g > -max_depth_cells * cell:
            out = grad / glen
            closest = x - g * out
            n = -out
            exact = False
    if exact:
        mid = mesh_id[o]
        q = wp.mesh_query_point_sign_winding_number(mid, x, max_dist)
        if q.result:
            closest = wp.mesh_eval_position(mid, q.face, q.u, q.v)
            e = x - closest
            d = wp.length(e)
            if d > min_dist:
                s = float(1.0)
                if q.sign < 0.0:
                    s = -1.0
                n = -s * e / d
            else:
                n = -wp.mesh_eval_face_normal(mid, q.face)
    closest_out[b, i] = closest
    normal_out[b, i] = n


@wp.kernel
def contact_wrench_kernel(
    # Model:
    com: wp.array(dtype=wp.vec3),
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    contacts_in: wp.array2d(dtype=wp.vec3),
    closest_in: wp.array2d(dtype=wp.vec3),
    normals_in: wp.array2d(dtype=wp.vec3),
    # Data out:
    torque_out: wp.array2d(dtype=wp.vec3),
    dist_out: wp.array2d(dtype=float),
):
    """Per contact: torque ``(x_i − com) × c_i`` and unsigned distance ``‖x_i − cp_i‖`` [m]; dim ``[B, K]``.

    ``closest_in`` and ``normals_in`` come from a contact query (:func:`contact_query_grid_kernel` or
    :func:`contact_query_mesh_kernel`; constants for the tape), so the gradient w.r.t. ``x_i`` is the lever-arm term
    and the distance gradient ``(x − cp)/‖x − cp‖``.
    """
    b, i = wp.tid()
    x = contacts_in[b, i]
    n = normals_in[b, i]
    torque_out[b, i] = wp.cross(x - com[grasp_object_in[b]], n)
    e = x - closest_in[b, i]
    e2 = wp.dot(e, e)
    d = float(0.0)
    if e2 > 0.0:
        d = wp.sqrt(e2)
    dist_out[b, i] = d


@wp.kernel
def wrench_sum_kernel(
    # Data in:
    normals_in: wp.array2d(dtype=wp.vec3),
    torques_in: wp.array2d(dtype=wp.vec3),
    dists_in: wp.array2d(dtype=float),
    # In:
    weight_contact: float,
    column_contact: int,
    # Data out:
    force_out: wp.array(dtype=wp.vec3),
    torque_out: wp.array(dtype=wp.vec3),
    contact_out: wp.array(dtype=float),
    energy_out: wp.array2d(dtype=float),
):
    """Per grasp: ``Σ c_i``, ``Σ r_i × c_i`` and the mean contact distance (into ``energy``); dim ``[B]``.

    Only linear sums here: the norm lives in :func:`force_closure_kernel` because Warp's adjoint does not replay the
    loop-carried sums of a dynamic loop.
    """
    b = wp.tid()
    k = normals_in.shape[1]
    f = wp.vec3(0.0, 0.0, 0.0)
    t = wp.vec3(0.0, 0.0, 0.0)
    s = float(0.0)
    for i in range(k):
        f += normals_in[b, i]
        t += torques_in[b, i]
        s += dists_in[b, i]
    contact = s / float(wp.max(k, 1))
    force_out[b] = f
    torque_out[b] = t
    contact_out[b] = contact
    energy_out[b, column_contact] = weight_contact * contact


@wp.kernel
def force_closure_kernel(
    # Data in:
    force_in: wp.array(dtype=wp.vec3),
    torque_in: wp.array(dtype=wp.vec3),
    # In:
    eps: float,
    weight_fc: float,
    column_fc: int,
    # Data out:
    fc_out: wp.array(dtype=float),
    energy_out: wp.array2d(dtype=float),
):
    """``L_FC[b] = sqrt(‖Σ c‖² + ‖Σ r × c‖² + eps²)`` into ``fc_out`` and ``energy``; dim ``[B]``."""
    b = wp.tid()
    f = force_in[b]
    t = torque_in[b]
    fc = wp.sqrt(wp.dot(f, f) + wp.dot(t, t) + eps * eps)
    fc_out[b] = fc
    energy_out[b, column_fc] = weight_fc * fc
