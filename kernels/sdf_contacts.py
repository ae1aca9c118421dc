"""Contacts of hand collision primitives against an object's signed distance, for the six-axis test's ``sdf`` collider.

Every hand primitive carries a fixed set of sample points in its shape frame (sphere: its centre, capsule: points on
its segment, both with the primitive's radius; box: points on its faces with radius 0). A sample is a contact slot:
slot ``(k, w)`` of world ``w`` tests sample ``k`` against the object of that world. Far samples are culled with a
coarse SDF grid of the object (conservative: a trilinear sample of exact distances is within ``cell·√3`` of the true
distance); the others get the exact closest point, distance and winding-number sign from the object's mesh BVH.

Output follows Newton's :class:`newton.Contacts` convention exactly (``newton/_src/sim/collide.py``,
``_write_contact_at_index``): shape 0 is the hand primitive, shape 1 the object; ``normal`` points from shape 0 to
shape 1 in world space; ``point0`` is the primitive's core point (sphere centre, capsule segment point, box surface
point) in its body frame, ``point1`` the closest object surface point in the object's body frame;
``margin0 = radius + shape_margin``, ``margin1 = shape_margin``; ``offset0 = margin0 · normal`` and ``offset1 =
−margin1 · normal``, each in its body frame. A slot is a contact when the surface separation ``signed distance −
margin0 − margin1`` is at most ``shape_gap[a] + shape_gap[b]`` (Newton's gap test).

A primitive keeps at most ``rows_per_shape`` contacts (``sdf_collider.ROWS_PER_SHAPE``). With more active samples
it keeps ``PICKS`` = 9 of them, its deepest active sample and the ones farthest along the eight diagonals
``(±1, ±1, ±1)`` of its shape frame (a box face pressed flat on a surface keeps its four corners, a capsule lying
along one keeps both ends of the touching stretch), first in slot order on ties, and fills its other rows with every
``stride``-th of the remaining active samples in slot order. Rows are fixed: hand shape ``h`` of world ``w`` owns
rows ``(w·H + h)·rows_per_shape …`` (unused rows carry shape −1), so the result does not depend on thread order or
on the other worlds, and no buffer can overflow.
"""

from __future__ import annotations

import warp as wp
from adfg_warp.kernels.sdf import grid_sdf_sample

SQRT3 = wp.constant(1.7320508)
FACE_NORMAL_BELOW = wp.constant(1.0e-4)
"""Closer to the surface than this [m], the normal is the closest face's: ``(p − closest) / distance`` would carry
the float32 rounding of the closest point divided by a tiny distance."""
PICKS = wp.constant(9)
"""Samples a reduced primitive always keeps: its deepest and the extremes along the eight diagonals."""


@wp.func
def grid_cull_distance(
    values: wp.array(dtype=float),
    base: int,
    res: int,
    origin: wp.vec3,
    cell: float,
    p: wp.vec3,
) -> float:
    """A lower bound [m] of the signed distance at ``p`` from one object's coarse grid (exact samples, clamped above):
    the trilinear sample minus ``cell·√3`` inside the grid box, the distance to the box outside it (the mesh lies
    inside the box)."""
    side = cell * float(res - 1)
    lo = origin
    hi = origin + wp.vec3(side, side, side)
    pc = wp.vec3(
        wp.min(wp.max(p[0], lo[0]), hi[0]),
        wp.min(wp.max(p[1], lo[1]), hi[1]),
        wp.min(wp.max(p[2], lo[2]), hi[2]),
    )
    e = p - pc
    e2 = wp.dot(e, e)
    if e2 > 0.0:
        return wp.sqrt(e2)
    return grid_sdf_sample(values, base, res, origin, cell, p) - SQRT3 * cell


@wp.func
def mesh_closest_signed(mesh: wp.uint64, p: wp.vec3, max_dist: float):
    """Closest surface point of a mesh to ``p`` within ``max_dist`` [m], the signed distance (winding-number sign,
    negative inside) and the outward unit normal at the closest point (the direction from it to ``p``, or the face
    normal within ``FACE_NORMAL_BELOW`` of the surface); ``found`` is False when no face is that close.
    Returns ``(found, closest, signed_distance, normal)``."""
    q = wp.mesh_query_point_sign_winding_number(mesh, p, max_dist)
    closest = wp.vec3(0.0)
    normal = wp.vec3(0.0, 0.0, 1.0)
    sd = float(0.0)
    if q.result:
        closest = wp.mesh_eval_position(mesh, q.face, q.u, q.v)
        diff = p - closest
        dist = wp.length(diff)
        sign = float(1.0)
        if q.sign < 0.0:
            sign = -1.0
        sd = sign * dist
        if dist > FACE_NORMAL_BELOW:
            normal = diff * (sign / dist)
        else:
            normal = wp.mesh_eval_face_normal(mesh, q.face)
    return q.result, closest, sd, normal


@wp.kernel(enable_backward=False)
def sdf_slot_contacts_kernel(
    # Model:
    shape_body: wp.array(dtype=int),
    shape_transform: wp.array(dtype=wp.transform),
    shape_margin: wp.array(dtype=float),
    shape_gap: wp.array(dtype=float),
    shape_source_ptr: wp.array(dtype=wp.uint64),
    shapes_per_world: int,
    object_shape: int,
    slot_shape: wp.array(dtype=int),
    slot_point: wp.array(dtype=wp.vec3),
    slot_radius: wp.array(dtype=float),
    world_grid: wp.array(dtype=int),
    grid_values: wp.array(dtype=float),
    grid_origin: wp.array(dtype=wp.vec3),
    grid_cell: wp.array(dtype=float),
    grid_res: int,
    # Data in:
    body_q_in: wp.array(dtype=wp.transform),
    world_done_in: wp.array(dtype=int),
    # Data out:
    active_out: wp.array2d(dtype=int),
    point0_out: wp.array2d(dtype=wp.vec3),
    point1_out: wp.array2d(dtype=wp.vec3),
    normal_out: wp.array2d(dtype=wp.vec3),
    margin0_out: wp.array2d(dtype=float),
    margin1_out: wp.array2d(dtype=float),
    separation_out: wp.array2d(dtype=float),
):
    """Test every contact slot: dim ``[S, W]`` (slot-major, so neighbouring threads are neighbouring worlds).

    ``slot_shape [S]`` is the hand shape of each slot (index within a world), ``slot_point [S]`` its sample point in
    that shape's frame and ``slot_radius [S]`` its radius [m]; ``object_shape`` is the object's shape index within a
    world, whose mesh is ``shape_source_ptr``; ``world_grid [W]`` picks the coarse grid of each world's object.
    Writes ``active_out [S, W]`` (1 = contact), the contact fields of active slots (module docstring) and their
    surface separation ``separation_out`` [m] (negative: penetration). A world with ``world_done_in[w] != 0`` (its
    verdict is decided) gets no contacts."""
    k, w = wp.tid()
    active_out[k, w] = 0
    if world_done_in[w] != 0:
        return
    a = w * shapes_per_world + slot_shape[k]
    b = w * shapes_per_world + object_shape
    body_a = shape_body[a]
    body_b = shape_body[b]
    X_a = body_q_in[body_a]
    X_b = body_q_in[body_b]
    p_body = wp.transform_point(shape_transform[a], slot_point[k])
    p_world = wp.transform_point(X_a, p_body)
    X_bs = shape_transform[b]
    X_ws = wp.transform_multiply(X_b, X_bs)
    p_obj = wp.transform_point(wp.transform_inverse(X_ws), p_world)

    m0 = slot_radius[k] + shape_margin[a]
    m1 = shape_margin[b]
    reach = m0 + m1 + shape_gap[a] + shape_gap[b]
    o = world_grid[w]
    lower = grid_cull_distance(grid_values, o * grid_res * grid_res * grid_res, grid_res, grid_origin[o],
                               grid_cell[o], p_obj)
    if lower > reach:
        return
    max_dist = wp.max(reach, -lower) + grid_cell[o]
    found, closest, sd, n_obj = mesh_closest_signed(shape_source_ptr[b], p_obj, max_dist)
    if not found:
        return
    sep = sd - m0 - m1
    if sep > shape_gap[a] + shape_gap[b]:
        return
    normal = -wp.transform_vector(X_ws, n_obj)  # from the hand primitive (shape 0) to the object (shape 1)
    active_out[k, w] = 1
    point0_out[k, w] = p_body
    point1_out[k, w] = wp.transform_point(X_bs, closest)
    normal_out[k, w] = normal
    margin0_out[k, w] = m0
    margin1_out[k, w] = m1
    separation_out[k, w] = sep


@wp.func
def diagonal(d: int) -> wp.vec3:
    """Diagonal ``d`` (0…7) of a shape frame, ``(±1, ±1, ±1)``: bit 0, 1, 2 of ``d`` set → x, y, z negative."""
    return wp.vec3(float(1 - 2 * (d & 1)), float(1 - 2 * ((d >> 1) & 1)), float(1 - 2 * ((d >> 2) & 1)))


@wp.kernel(enable_backward=False)
def sdf_reduce_contacts_kernel(
    # Model:
    shape_body: wp.array(dtype=int),
    shapes_per_world: int,
    object_shape: int,
    hand_shape: wp.array(dtype=int),
    shape_slot_start: wp.array(dtype=int),
    slot_point: wp.array(dtype=wp.vec3),
    rows_per_shape: int,
    # Data in:
    body_q_in: wp.array(dtype=wp.transform),
    active_in: wp.array2d(dtype=int),
    point0_in: wp.array2d(dtype=wp.vec3),
    point1_in: wp.array2d(dtype=wp.vec3),
    normal_in: wp.array2d(dtype=wp.vec3),
    margin0_in: wp.array2d(dtype=float),
    margin1_in: wp.array2d(dtype=float),
    separation_in: wp.array2d(dtype=float),
    # Data out:
    shape0_out: wp.array(dtype=wp.int32),
    shape1_out: wp.array(dtype=wp.int32),
    point0_out: wp.array(dtype=wp.vec3),
    point1_out: wp.array(dtype=wp.vec3),
    offset0_out: wp.array(dtype=wp.vec3),
    offset1_out: wp.array(dtype=wp.vec3),
    normal_out: wp.array(dtype=wp.vec3),
    margin0_out: wp.array(dtype=wp.float32),
    margin1_out: wp.array(dtype=wp.float32),
    tids_out: wp.array(dtype=wp.int32),
    shape_active_out: wp.array2d(dtype=int),
):
    """Reduce the active slots of one hand shape in one world to at most ``rows_per_shape`` (> ``PICKS``) contacts
    (module docstring) and write them, in slot order, into its fixed rows of Newton's contact arrays; dim ``[H, W]``.

    ``hand_shape [H]`` are the hand shapes (index within a world), whose slots are ``shape_slot_start[h] …
    shape_slot_start[h + 1] − 1``. ``shape_active_out [H, W]`` gets the number of active slots before reduction."""
    h, w = wp.tid()
    start = shape_slot_start[h]
    end = shape_slot_start[h + 1]
    pick = wp.vector(length=9, dtype=int)
    score = wp.vector(length=9, dtype=float)
    for j in range(PICKS):
        pick[j] = -1
    count = int(0)
    for k in range(start, end):
        if active_in[k, w] != 0:
            count += 1
            s = -separation_in[k, w]
            if pick[0] < 0 or s > score[0]:
                pick[0] = k
                score[0] = s
            for d in range(8):
                s = wp.dot(slot_point[k], diagonal(d))
                if pick[d + 1] < 0 or s > score[d + 1]:
                    pick[d + 1] = k
                    score[d + 1] = s
    shape_active_out[h, w] = count
    a = w * shapes_per_world + hand_shape[h]
    b = w * shapes_per_world + object_shape
    R_a_inv = wp.quat_inverse(wp.transform_get_rotation(body_q_in[shape_body[a]]))
    R_b_inv = wp.quat_inverse(wp.transform_get_rotation(body_q_in[shape_body[b]]))
    row = (w * hand_shape.shape[0] + h) * rows_per_shape
    end_row = row + rows_per_shape
    # Up to rows_per_shape active samples: all of them, or the picks plus every stride-th other one.
    stride = int(1)
    if count > rows_per_shape:
        stride = (count - PICKS + rows_per_shape - PICKS - 1) // (rows_per_shape - PICKS)
    if count > 0:
        other = int(0)
        for k in range(start, end):
            chosen = int(0)
            if active_in[k, w] != 0:
                if count <= rows_per_shape:
                    chosen = 1
                else:
                    for j in range(PICKS):
                        if pick[j] == k:
                            chosen = 1
                    if chosen == 0:
                        if other % stride == 0:
                            chosen = 1
                        other += 1
            if chosen != 0 and row < end_row:
                n = normal_in[k, w]
                m0 = margin0_in[k, w]
                m1 = margin1_in[k, w]
                shape0_out[row] = a
                shape1_out[row] = b
                point0_out[row] = point0_in[k, w]
                point1_out[row] = point1_in[k, w]
                offset0_out[row] = wp.quat_rotate(R_a_inv, m0 * n)
                offset1_out[row] = wp.quat_rotate(R_b_inv, -m1 * n)
                normal_out[row] = n
                margin0_out[row] = m0
                margin1_out[row] = m1
                tids_out[row] = 0
                row += 1
    while row < end_row:
        shape0_out[row] = -1
        shape1_out[row] = -1
        row += 1


@wp.kernel(enable_backward=False)
def note_row_overflow_kernel(
    # In:
    njmax: int,
    # Data in:
    nefc_in: wp.array(dtype=int),
    # Data out:
    overflow_out: wp.array(dtype=int),
):
    """Sticky per-world flag: ``overflow_out[w] = 1`` once the solver's last step wanted more constraint rows
    (``nefc_in[w]``, MuJoCo Warp's unclamped count) than it holds (``njmax``), i.e. dropped some; dim ``[W]``."""
    w = wp.tid()
    if nefc_in[w] > njmax:
        overflow_out[w] = 1


@wp.kernel(enable_backward=False)
def set_contact_count_kernel(
    # In:
    count: int,
    # Data out:
    contact_count_out: wp.array(dtype=wp.int32),
):
    """``contact_count_out[0] = count`` (all fixed rows; inactive ones carry shape −1); dim 1."""
    contact_count_out[0] = count
