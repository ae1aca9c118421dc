"""One-shot queries of the loss kernels outside the energy: exact and grid object SDF at points, d_IP, primitive
SDFs (host results, for metrics, inspection and tests), and the input checks the energy shares."""

from __future__ import annotations

from typing import Any

import numpy as np
import warp as wp

from adfg_warp.energy.config import default_loss_config
from adfg_warp.energy.geometry import HandGeometry
from adfg_warp.errors import KernelInputError
from adfg_warp.kernels import primitives as prim_kernels
from adfg_warp.kernels import reduce as reduce_kernels
from adfg_warp.kernels import sdf as sdf_kernels
from adfg_warp.objects.model import ObjectModel


def check_array(name: str, a: Any, dtype, shape: tuple, device: str) -> None:
    """Raise :class:`KernelInputError` naming ``name`` unless ``a`` is a ``wp.array`` of this dtype, shape, device."""
    if not isinstance(a, wp.array):
        raise KernelInputError(f"{name}: expected a wp.array, got {type(a).__name__}")
    if a.dtype != dtype:
        raise KernelInputError(f"{name}: dtype {wp.types.type_repr(a.dtype)}, expected {wp.types.type_repr(dtype)}")
    if tuple(a.shape) != tuple(shape):
        raise KernelInputError(f"{name}: shape {tuple(a.shape)}, expected {tuple(shape)}")
    if str(a.device) != str(device):
        raise KernelInputError(f"{name}: on device {a.device}, expected {device}; move it with .to({device!r})")


def check_object_index(objects: ObjectModel, grasp_object: wp.array) -> np.ndarray:
    """The host copy of ``grasp_object [B]`` after checking that it indexes ``objects``."""
    check_array("grasp_object", grasp_object, wp.int32, (grasp_object.shape[0],), objects.device)
    idx = grasp_object.numpy()
    if len(idx) and (idx.min() < 0 or idx.max() >= objects.object_count):
        raise KernelInputError(f"grasp_object: values must be in [0, {objects.object_count - 1}]")
    return idx


def exact_object_sdf(objects: ObjectModel, grasp_object: wp.array, points: wp.array, *,
                     max_dist_scale: float | None = None) -> np.ndarray:
    """Exact SDF [m] of world points ``[B, P]`` in each grasp's object (BVH + winding number), host ``[B, P]``.

    Points farther than ``max_dist_scale × extent`` from the surface report that bound (positive); ``None``: the
    configured ``loss_options.exact_max_dist_scale``.
    """
    sdf, _ = _exact(objects, grasp_object, points, max_dist_scale)
    return sdf.numpy()


def exact_penetration_depth(objects: ObjectModel, grasp_object: wp.array, points: wp.array, *,
                            max_dist_scale: float | None = None, cull_cells: float | None = 2.0) -> np.ndarray:
    """d_IP per grasp: max depth [m] of ``points [B, P]`` inside the object (0 when none is inside), host [B].

    ``max_dist_scale`` as in :func:`exact_object_sdf`.
    ``cull_cells``: points the SDF grid puts more than this many cells outside skip the exact query (the grid's
    error is below half a cell, tests/kernels); ``None`` queries every point exactly.
    """
    if points.shape[1] == 0:
        return np.zeros(points.shape[0])
    if cull_cells is None:
        _, depth = _exact(objects, grasp_object, points, max_dist_scale)
    else:
        check_object_index(objects, grasp_object)
        check_array("points", points, wp.vec3, (grasp_object.shape[0], points.shape[1]), objects.device)
        depth = wp.zeros(points.shape, dtype=float, device=objects.device)
        max_dist = _max_dist(objects, max_dist_scale)
        wp.launch(sdf_kernels.exact_depth_culled_kernel, dim=points.shape,
                  inputs=[objects.mesh_id, objects.sdf_values, objects.sdf_origin, objects.sdf_cell, objects.sdf_res,
                          max_dist, float(cull_cells), grasp_object, points],
                  outputs=[depth], device=objects.device)
    out = wp.zeros(points.shape[0], dtype=float, device=objects.device)
    wp.launch(reduce_kernels.row_max_kernel, dim=points.shape[0], inputs=[depth], outputs=[out], device=objects.device)
    return out.numpy()


def _max_dist(objects: ObjectModel, max_dist_scale: float | None) -> float:
    """Search radius [m] of the exact queries: ``scale × the largest object extent`` + 1 mm."""
    if max_dist_scale is None:
        max_dist_scale = default_loss_config().options.exact_max_dist_scale
    return float(max_dist_scale * objects.host["extent"].max() + 1e-3)


def _exact(objects, grasp_object, points, max_dist_scale):
    check_object_index(objects, grasp_object)
    check_array("points", points, wp.vec3, (grasp_object.shape[0], points.shape[1]), objects.device)
    max_dist = _max_dist(objects, max_dist_scale)
    sdf = wp.zeros(points.shape, dtype=float, device=objects.device)
    depth = wp.zeros(points.shape, dtype=float, device=objects.device)
    wp.launch(sdf_kernels.exact_sdf_points_kernel, dim=points.shape,
              inputs=[objects.mesh_id, max_dist, grasp_object, points], outputs=[sdf, depth], device=objects.device)
    return sdf, depth


def grid_object_sdf(objects: ObjectModel, grasp_object: wp.array, points: wp.array, *,
                    out: wp.array | None = None) -> wp.array:
    """Grid SDF [m] (trilinear, differentiable) of world points ``[B, P]``; writes into ``out`` when given."""
    check_object_index(objects, grasp_object)
    check_array("points", points, wp.vec3, (grasp_object.shape[0], points.shape[1]), objects.device)
    if out is None:
        out = wp.zeros(points.shape, dtype=float, device=objects.device, requires_grad=points.requires_grad)
    wp.launch(sdf_kernels.grid_sdf_points_kernel, dim=points.shape,
              inputs=[objects.sdf_values, objects.sdf_origin, objects.sdf_cell, objects.sdf_res, grasp_object, points],
              outputs=[out], device=objects.device)
    return out


def primitive_sdf(hand: HandGeometry, link_X_world: wp.array, points: wp.array) -> np.ndarray:
    """SDF [m] of every hand primitive at world points ``[B, N]``, host ``[B, N, C]`` (inspection / tests)."""
    B, N = points.shape
    check_array("link_X_world", link_X_world, wp.transform, (B, hand.link_count), hand.device)
    out = wp.zeros((B, N, hand.prim_count), dtype=float, device=hand.device)
    wp.launch(prim_kernels.prim_sdf_points_kernel, dim=(B, N, hand.prim_count),
              inputs=[hand.prim_link, hand.prim_type, hand.prim_X_link, hand.prim_size, link_X_world, points],
              outputs=[out], device=hand.device)
    return out.numpy()
