"""d_IP from the hand's collision geometry: the deepest point of any collision primitive's surface inside the
object (exact mesh SDF), found by the branch and bound of ``kernels/penetration.py`` to within a stated tolerance.

This is the synthesis filter's d_IP (docs/synthesis.md, "d_IP"); a metric, never differentiated.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from adfg_warp.energy.geometry import HandGeometry
from adfg_warp.energy.queries import _max_dist, check_array, check_object_index
from adfg_warp.errors import KernelInputError
from adfg_warp.kernels import penetration as pen_kernels
from adfg_warp.kernels.enums import PrimType
from adfg_warp.objects.model import ObjectModel

D_IP_TOLERANCE = 1e-4
"""Error bound τ [m] of :func:`primitive_penetration_depth`: the result is within τ below the true maximum depth."""


def hand_faces(hand: HandGeometry) -> tuple[np.ndarray, np.ndarray]:
    """``(face_prim [H], face_index [H])``: every surface face of every primitive of ``hand`` (int32)."""
    types = hand.prim_type.numpy()
    prim = [c for c, t in enumerate(types) for _ in range(pen_kernels.FACE_COUNT[PrimType(int(t))])]
    face = [f for t in types for f in range(pen_kernels.FACE_COUNT[PrimType(int(t))])]
    return np.asarray(prim, np.int32), np.asarray(face, np.int32)


def primitive_penetration_depth(objects: ObjectModel, hand: HandGeometry, grasp_object: wp.array,
                                link_X_world: wp.array, *, tolerance: float = D_IP_TOLERANCE,
                                max_dist_scale: float | None = None, stats: dict | None = None) -> np.ndarray:
    """d_IP per grasp [m], host ``[B]``: the maximum depth of the surfaces of the hand's collision primitives (at
    the link poses ``link_X_world [B, L]``, object frame) inside each grasp's object; 0 when none penetrates.

    Guarantee: ``true − tolerance ≤ result ≤ true`` (exact SDF, float32). ``max_dist_scale`` as in
    :func:`~adfg_warp.energy.queries.exact_object_sdf`. ``stats`` (optional) receives ``patches`` (SDF queries
    made) and ``levels``.
    """
    if not tolerance > 0.0:
        raise KernelInputError(f"primitive_penetration_depth: tolerance {tolerance!r} must be > 0 [m]")
    check_object_index(objects, grasp_object)
    B, d = grasp_object.shape[0], objects.device
    check_array("link_X_world", link_X_world, wp.transform, (B, hand.link_count), d)
    best = wp.zeros(B, dtype=float, device=d)
    face_prim, face_index = hand_faces(hand)
    H = len(face_prim)
    if B == 0 or H == 0:
        return best.numpy()
    n = B * H
    nodes = _nodes(n, d)
    wp.launch(pen_kernels.surface_roots_kernel, dim=(B, H),
              inputs=[wp.array(face_prim, dtype=wp.int32, device=d), wp.array(face_index, dtype=wp.int32, device=d)],
              outputs=list(nodes), device=d)
    max_dist = _max_dist(objects, max_dist_scale)
    count = wp.zeros(1, dtype=wp.int32, device=d)
    patches = levels = 0
    model = [objects.mesh_id, hand.prim_link, hand.prim_type, hand.prim_X_link, hand.prim_size, objects.sdf_values,
             objects.sdf_origin, objects.sdf_cell, objects.sdf_res]
    best_prev = wp.zeros(B, dtype=float, device=d)
    while n:
        bound = wp.empty(n, dtype=float, device=d)
        rho = wp.empty(n, dtype=float, device=d)
        live = [a[:n] for a in nodes]
        wp.copy(best_prev, best)
        wp.launch(pen_kernels.surface_eval_kernel, dim=n,
                  inputs=[*model, max_dist, float(tolerance), grasp_object, link_X_world, best_prev, *live],
                  outputs=[bound, rho, best], device=d)
        patches += n
        levels += 1
        children = _nodes(4 * n, d)
        count.zero_()
        wp.launch(pen_kernels.surface_split_kernel, dim=n, inputs=[float(tolerance), best, *live, bound, rho],
                  outputs=[count, *children], device=d)
        n = int(count.numpy()[0])
        nodes = children
    if stats is not None:
        stats.update(patches=patches, levels=levels)
    return best.numpy()


def _nodes(n: int, device: str) -> tuple[wp.array, wp.array, wp.array, wp.array]:
    """Patch rows ``(grasp, primitive, face, (u0, v0, du, dv))`` for ``n`` patches."""
    return (wp.empty(n, dtype=wp.int32, device=device), wp.empty(n, dtype=wp.int32, device=device),
            wp.empty(n, dtype=wp.int32, device=device), wp.empty(n, dtype=wp.vec4, device=device))
