"""The grasp energy room: loss terms of a batch of grasps (Warp kernels on a tape), filter metrics, one-shot SDF
queries, the loss configuration and the torch interop (:mod:`adfg_warp.energy.torch_ops`, imported on demand so
that this package needs no torch).

Modules: ``config`` (term names, :class:`LossWeights`, :class:`LossOptions`, :class:`LossConfig`), ``geometry``
(:class:`HandGeometry`, :class:`HandBatch`), ``grasp_energy`` (:class:`GraspEnergy`), ``queries`` (exact / grid
SDF, surface-sample d_IP, primitive SDFs), ``penetration`` (d_IP of the collision primitives, the filter's). Floor 3:
imports ``hands``, ``objects`` and ``kernels`` only.
"""

from adfg_warp.energy.config import (
    CONTACT_QUERIES,
    TERM_NAMES,
    TERM_WEIGHT,
    LossConfig,
    LossOptions,
    LossWeights,
    default_loss_config,
    term_column,
)
from adfg_warp.energy.geometry import HandBatch, HandGeometry
from adfg_warp.energy.grasp_energy import GraspEnergy
from adfg_warp.energy.queries import exact_object_sdf, exact_penetration_depth, grid_object_sdf, primitive_sdf

__all__ = [
    "CONTACT_QUERIES",
    "TERM_NAMES",
    "TERM_WEIGHT",
    "GraspEnergy",
    "HandBatch",
    "HandGeometry",
    "LossConfig",
    "LossOptions",
    "LossWeights",
    "default_loss_config",
    "exact_object_sdf",
    "exact_penetration_depth",
    "grid_object_sdf",
    "primitive_sdf",
    "term_column",
]
