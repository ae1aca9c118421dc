"""Hand collision primitives against the object mesh: the deepest point of any primitive's surface inside the object
(d_IP), by branch and bound over surface patches with the exact, 1-Lipschitz object SDF.

Every primitive surface is a set of faces, each a map ``(u, v) ∈ [0, 1]² → surface point`` (primitive frame):

* BOX: 6 planar faces; SPHERE: the 6 faces of a cube projected onto the sphere (cube map);
* CAPSULE: face 0 the cylinder (``θ = 2πu``, ``z = h(2v − 1)``), faces 1–5 the upper hemisphere about ``(0, 0, h)``
  (the cube map's +z face and the upper halves of its four side faces), faces 6–10 the lower one, mirrored.

:func:`face_stretch` gives ``(L_u, L_v)`` with ``|∂p/∂u| ≤ L_u`` and ``|∂p/∂v| ≤ L_v`` on the face, so every point of
a patch ``[u0, u0 + du] × [v0, v0 + dv]`` lies within ``ρ = (L_u du + L_v dv) / 2`` of the patch centre. The SDF is
1-Lipschitz, so no point of the patch is deeper than ``−sdf(centre) + ρ``: a patch whose bound cannot beat the best
depth found so far by more than the tolerance ``τ`` is dropped, one with ``ρ ≤ τ`` is a leaf, every other patch splits
into 2 × 2. The result ``R`` of a grasp satisfies ``M − τ ≤ R ≤ M`` (``M``: the true maximum depth of the hand's
primitive surfaces inside the object, exact SDF up to float32).

Patches are rows of flat arrays (``node_grasp``, ``node_prim``, ``node_face``, ``node_uv`` = ``(u0, v0, du, dv)``);
one level is an evaluate launch (exact SDF at the centres, per-grasp best by ``atomic_max``, which is order
independent) followed by a split launch that writes the surviving patches' children. Which patches survive depends
only on the previous levels' results, so the result is the same whatever the thread order.
"""

from __future__ import annotations

import warp as wp

from .enums import PrimType
from .sdf import grid_sdf_sample, mesh_sdf_exact

FACE_COUNT = {PrimType.SPHERE: 6, PrimType.CAPSULE: 11, PrimType.BOX: 6}
"""Faces of each primitive type (host table; :func:`face_point` knows the same layout)."""

_SPHERE = wp.constant(int(PrimType.SPHERE))
_CAPSULE = wp.constant(int(PrimType.CAPSULE))
_TWO_PI = wp.constant(6.283185307179586)


@wp.func
def unit_axis(a: int) -> wp.vec3:
    """The unit vector along axis ``a`` (0, 1, 2)."""
    if a == 0:
        return wp.vec3(1.0, 0.0, 0.0)
    if a == 1:
        return wp.vec3(0.0, 1.0, 0.0)
    return wp.vec3(0.0, 0.0, 1.0)


@wp.func
def cube_face_dir(face: int, u: float, v: float) -> wp.vec3:
    """Point ``±e_a + (2u − 1) e_b + (2v − 1) e_c`` of cube face ``face`` (axis ``a = face // 2``, sign + for even
    faces, ``b, c`` the next axes cyclically); its length is at least 1."""
    a = face // 2
    s = 1.0 - 2.0 * float(face % 2)
    return s * unit_axis(a) + (2.0 * u - 1.0) * unit_axis((a + 1) % 3) + (2.0 * v - 1.0) * unit_axis((a + 2) % 3)


@wp.func
def cap_dir(k: int, u: float, v: float) -> wp.vec3:
    """Point of face ``k`` (0–4) of the upper half of the cube ``[−1, 1]² × [0, 1]``: 0 the top (+z), 1–4 the upper
    halves of the +x, −x, +y, −y sides (``z = v``); its length is at least 1."""
    a = 2.0 * u - 1.0
    if k == 0:
        return wp.vec3(a, 2.0 * v - 1.0, 1.0)
    if k == 1:
        return wp.vec3(1.0, a, v)
    if k == 2:
        return wp.vec3(-1.0, a, v)
    if k == 3:
        return wp.vec3(a, 1.0, v)
    return wp.vec3(a, -1.0, v)


@wp.func
def face_point(prim_type: int, size: wp.vec3, face: int, u: float, v: float) -> wp.vec3:
    """Surface point (primitive frame) of ``face`` at ``(u, v) ∈ [0, 1]²`` (layout in the module docstring)."""
    if prim_type == _SPHERE:
        return size[0] * wp.normalize(cube_face_dir(face, u, v))
    if prim_type == _CAPSULE:
        r = size[0]
        h = size[1]
        if face == 0:
            t = _TWO_PI * u
            return wp.vec3(r * wp.cos(t), r * wp.sin(t), h * (2.0 * v - 1.0))
        if face <= 5:
            return wp.vec3(0.0, 0.0, h) + r * wp.normalize(cap_dir(face - 1, u, v))
        d = r * wp.normalize(cap_dir(face - 6, u, v))
        return wp.vec3(d[0], d[1], -h - d[2])
    a = face // 2
    b = (a + 1) % 3
    c = (a + 2) % 3
    s = 1.0 - 2.0 * float(face % 2)
    return (s * size[a]) * unit_axis(a) + ((2.0 * u - 1.0) * size[b]) * unit_axis(b) + (
        (2.0 * v - 1.0) * size[c]) * unit_axis(c)


@wp.func
def face_stretch(prim_type: int, size: wp.vec3, face: int) -> wp.vec2:
    """Bounds ``(L_u, L_v)`` [m] on ``|∂p/∂u|``, ``|∂p/∂v|`` over ``face`` (the projection ``w → r w/|w|`` shrinks
    lengths by ``r/|w| ≤ r`` since ``|w| ≥ 1`` on the cube faces)."""
    if prim_type == _SPHERE:
        return wp.vec2(2.0 * size[0], 2.0 * size[0])
    if prim_type == _CAPSULE:
        if face == 0:
            return wp.vec2(_TWO_PI * size[0], 2.0 * size[1])
        if face == 1 or face == 6:
            return wp.vec2(2.0 * size[0], 2.0 * size[0])
        return wp.vec2(2.0 * size[0], size[0])
    a = face // 2
    return wp.vec2(2.0 * size[(a + 1) % 3], 2.0 * size[(a + 2) % 3])


@wp.kernel(enable_backward=False)
def surface_roots_kernel(
    # Model:
    face_prim: wp.array(dtype=wp.int32),
    face_index: wp.array(dtype=wp.int32),
    # Data out:
    node_grasp_out: wp.array(dtype=wp.int32),
    node_prim_out: wp.array(dtype=wp.int32),
    node_face_out: wp.array(dtype=wp.int32),
    node_uv_out: wp.array(dtype=wp.vec4),
):
    """One root patch (the whole face) per grasp and hand face: row ``b · H + k`` for face ``k`` of the hand's ``H``
    faces (``face_prim [H]``, ``face_index [H]``); dim ``[B, H]``."""
    b, k = wp.tid()
    n = b * face_prim.shape[0] + k
    node_grasp_out[n] = b
    node_prim_out[n] = face_prim[k]
    node_face_out[n] = face_index[k]
    node_uv_out[n] = wp.vec4(0.0, 0.0, 1.0, 1.0)


@wp.kernel(enable_backward=False)
def surface_eval_kernel(
    # Model:
    mesh_id: wp.array(dtype=wp.uint64),
    prim_link: wp.array(dtype=wp.int32),
    prim_type: wp.array(dtype=wp.int32),
    prim_X_link: wp.array(dtype=wp.transform),
    prim_size: wp.array(dtype=wp.vec3),
    sdf_values: wp.array(dtype=float),
    sdf_origin: wp.array(dtype=wp.vec3),
    sdf_cell: wp.array(dtype=float),
    sdf_res: int,
    # In:
    max_dist: float,
    tolerance: float,
    # Data in:
    grasp_object_in: wp.array(dtype=wp.int32),
    link_X_world_in: wp.array2d(dtype=wp.transform),
    best_in: wp.array(dtype=float),
    node_grasp_in: wp.array(dtype=wp.int32),
    node_prim_in: wp.array(dtype=wp.int32),
    node_face_in: wp.array(dtype=wp.int32),
    node_uv_in: wp.array(dtype=wp.vec4),
    # Data out:
    node_bound_out: wp.array(dtype=float),
    node_rho_out: wp.array(dtype=float),
    best_out: wp.array(dtype=float),
):
    """Exact SDF at each patch centre: ``best_out[b] ← max(best, −sdf)`` and the patch's depth bound
    ``−sdf + ρ`` and radius ``ρ`` [m]; dim ``[N]`` patches.

    ``best_in`` is the best depth of the previous levels (a copy, so every thread reads the same value). A centre
    with no face within ``D = ρ + best_in + τ`` has ``|sdf| ≥ D``; where the grid puts it more than one cell outside
    (the grid's error is below half a cell, tests/kernels) it is outside: ``sdf ≥ D`` puts its bound below
    ``best_in + τ`` (it is dropped), with no winding number computed; elsewhere the full exact query runs."""
    n = wp.tid()
    b = node_grasp_in[n]
    c = node_prim_in[n]
    f = node_face_in[n]
    uv = node_uv_in[n]
    t = prim_type[c]
    size = prim_size[c]
    o = grasp_object_in[b]
    p_local = face_point(t, size, f, uv[0] + 0.5 * uv[2], uv[1] + 0.5 * uv[3])
    X = link_X_world_in[b, prim_link[c]] * prim_X_link[c]
    x = wp.transform_point(X, p_local)
    L = face_stretch(t, size, f)
    rho = 0.5 * (L[0] * uv[2] + L[1] * uv[3])
    near = wp.min(rho + best_in[b] + tolerance, max_dist)
    q = wp.mesh_query_point_sign_winding_number(mesh_id[o], x, near)
    sdf = float(0.0)
    if q.result:
        sdf = wp.length(x - wp.mesh_eval_position(mesh_id[o], q.face, q.u, q.v))
        if q.sign < 0.0:
            sdf = -sdf
    else:
        g = grid_sdf_sample(sdf_values, o * sdf_res * sdf_res * sdf_res, sdf_res, sdf_origin[o], sdf_cell[o], x)
        if g > sdf_cell[o]:
            sdf = near
        else:
            sdf = mesh_sdf_exact(mesh_id[o], x, max_dist)
    node_bound_out[n] = rho - sdf
    node_rho_out[n] = rho
    if sdf < 0.0:
        wp.atomic_max(best_out, b, -sdf)


@wp.kernel(enable_backward=False)
def surface_split_kernel(
    # In:
    tolerance: float,
    # Data in:
    best_in: wp.array(dtype=float),
    node_grasp_in: wp.array(dtype=wp.int32),
    node_prim_in: wp.array(dtype=wp.int32),
    node_face_in: wp.array(dtype=wp.int32),
    node_uv_in: wp.array(dtype=wp.vec4),
    node_bound_in: wp.array(dtype=float),
    node_rho_in: wp.array(dtype=float),
    # Data out:
    count_out: wp.array(dtype=wp.int32),
    node_grasp_out: wp.array(dtype=wp.int32),
    node_prim_out: wp.array(dtype=wp.int32),
    node_face_out: wp.array(dtype=wp.int32),
    node_uv_out: wp.array(dtype=wp.vec4),
):
    """Patches that are not leaves (``ρ > τ``) and may hold a point deeper than ``best + τ`` write their four
    children (rows from ``count_out[0]``, which the caller zeroes); dim ``[N]`` patches."""
    n = wp.tid()
    b = node_grasp_in[n]
    if node_rho_in[n] <= tolerance or node_bound_in[n] <= best_in[b] + tolerance:
        return
    k = wp.atomic_add(count_out, 0, 4)
    uv = node_uv_in[n]
    du = 0.5 * uv[2]
    dv = 0.5 * uv[3]
    for i in range(4):
        node_grasp_out[k + i] = b
        node_prim_out[k + i] = node_prim_in[n]
        node_face_out[k + i] = node_face_in[n]
        node_uv_out[k + i] = wp.vec4(uv[0] + float(i % 2) * du, uv[1] + float(i // 2) * dv, du, dv)
