"""Torch interop of the loss kernels: zero-copy tensor ↔ wp.array and autograd Functions whose backward is a wp.Tape.

Transforms are torch tensors ``[..., 7]`` = ``(p_xyz, q_xyzw)``; points ``[..., 3]``; all float32 on the Warp
device's torch twin (``cpu`` or ``cuda:N``). One forward/backward pair at a time per :class:`GraspEnergy` (its
reusable buffers hold the forward values the backward replays); a second forward before the backward raises.
"""

from __future__ import annotations

import numpy as np
import torch
import warp as wp

from adfg_warp.energy.config import TERM_NAMES
from adfg_warp.energy.geometry import HandBatch
from adfg_warp.energy.grasp_energy import GraspEnergy
from adfg_warp.errors import KernelInputError
from adfg_warp.kernels import sdf as sdf_kernels
from adfg_warp.objects.model import ObjectModel

_FLOAT_FIELDS = (
    ("surface_points", wp.vec3, 3),
    ("link_X_world", wp.transform, 7),
    ("anchor_func", wp.vec3, 3),
    ("anchor_grasp", wp.vec3, 3),
    ("contact_points", wp.vec3, 3),
)


def to_warp(t: torch.Tensor, dtype=None, *, requires_grad: bool = False, name: str = "tensor") -> wp.array:
    """Zero-copy view of a contiguous torch tensor as a ``wp.array`` (``dtype`` e.g. ``wp.vec3`` for ``[..., 3]``)."""
    if not isinstance(t, torch.Tensor):
        raise KernelInputError(f"{name}: expected a torch.Tensor, got {type(t).__name__}")
    if t.dtype not in (torch.float32, torch.int32):
        raise KernelInputError(f"{name}: dtype {t.dtype}; convert with .float() (or .int() for indices)")
    return wp.from_torch(t.contiguous(), dtype=dtype, requires_grad=requires_grad)


def to_torch(a: wp.array) -> torch.Tensor:
    """Zero-copy torch view of a ``wp.array`` (vector dtypes gain a trailing axis)."""
    return wp.to_torch(a, requires_grad=False)


class _EnergyFunction(torch.autograd.Function):
    @staticmethod
    def forward(ctx, energy: GraspEnergy, check: bool, grasp_object, grasp_finger, *tensors):
        arrays = {}
        for (name, dtype, width), t in zip(_FLOAT_FIELDS, tensors):
            if t.dim() != 3 or t.shape[-1] != width:
                raise KernelInputError(f"{name}: shape {tuple(t.shape)}, expected [B, n, {width}]")
            arrays[name] = to_warp(t.detach().float(), dtype, requires_grad=True, name=name)
        batch = HandBatch(
            grasp_object=to_warp(grasp_object.int(), wp.int32, name="grasp_object"),
            grasp_finger=to_warp(grasp_finger.int(), wp.int32, name="grasp_finger"),
            **arrays,
        )
        tape = wp.Tape()
        with tape:
            energy.evaluate(batch, check=check)
        energy._torch_generation = getattr(energy, "_torch_generation", 0) + 1
        ctx.energy, ctx.tape, ctx.batch = energy, tape, batch
        ctx.generation = energy._torch_generation
        ctx.arrays = [arrays[name] for name, _, _ in _FLOAT_FIELDS]
        return to_torch(energy.energy).clone()

    @staticmethod
    def backward(ctx, grad_energy):
        energy = ctx.energy
        if energy._torch_generation != ctx.generation:
            raise KernelInputError(
                "TorchGraspEnergy: another forward ran on the same GraspEnergy before this backward; call backward "
                "first or use one GraspEnergy per pending graph"
            )
        seed = to_warp(grad_energy.contiguous().float(), name="grad_energy")
        ctx.tape.backward(grads={energy.energy: seed})
        grads = [to_torch(a.grad).clone() for a in ctx.arrays]
        ctx.tape.zero()
        return (None, None, None, None, *grads)


class TorchGraspEnergy:
    """Call with torch tensors; returns the weighted energy ``[B, term_count]`` (columns ``TERM_NAMES``).

    Gradients w.r.t. surface points, link transforms, anchors and contacts come from the Warp tape.
    """

    term_names = TERM_NAMES

    def __init__(self, energy: GraspEnergy, *, check: bool = True):
        self.energy = energy
        self.check = check
        """Validate shapes and object indices on every call (one host sync); turn off in tight loops."""

    def __call__(
        self,
        grasp_object: torch.Tensor,
        surface_points: torch.Tensor,
        link_X_world: torch.Tensor,
        anchor_func: torch.Tensor,
        anchor_grasp: torch.Tensor,
        contact_points: torch.Tensor,
        grasp_finger: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Shapes: ``grasp_object [B]`` int, points ``[B, n, 3]``, ``link_X_world [B, L, 7]``; returns ``[B, T]``."""
        if grasp_finger is None:
            grasp_finger = torch.zeros_like(grasp_object)
        return _EnergyFunction.apply(self.energy, self.check, grasp_object, grasp_finger, surface_points, link_X_world,
                                     anchor_func, anchor_grasp, contact_points)


class _GridSdfFunction(torch.autograd.Function):
    @staticmethod
    def forward(ctx, objects: ObjectModel, grasp_object, points):
        pts = to_warp(points.detach().float().contiguous(), wp.vec3, requires_grad=True, name="points")
        g = to_warp(grasp_object.int(), wp.int32, name="grasp_object")
        out = wp.zeros(pts.shape, dtype=float, device=objects.device, requires_grad=True)
        tape = wp.Tape()
        with tape:
            wp.launch(sdf_kernels.grid_sdf_points_kernel, dim=pts.shape,
                      inputs=[objects.sdf_values, objects.sdf_origin, objects.sdf_cell, objects.sdf_res, g, pts],
                      outputs=[out], device=objects.device)
        ctx.tape, ctx.pts, ctx.out = tape, pts, out
        return to_torch(out).clone()

    @staticmethod
    def backward(ctx, grad_out):
        ctx.tape.backward(grads={ctx.out: to_warp(grad_out.contiguous().float(), name="grad_out")})
        grad = to_torch(ctx.pts.grad).clone()
        ctx.tape.zero()
        return None, None, grad


def grid_sdf(objects: ObjectModel, grasp_object: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
    """Differentiable grid SDF [m] of torch points ``[B, P, 3]`` in each grasp's object; returns ``[B, P]``."""
    if points.dim() != 3 or points.shape[-1] != 3 or points.shape[0] != grasp_object.shape[0]:
        raise KernelInputError(f"points: shape {tuple(points.shape)}, expected [B={grasp_object.shape[0]}, P, 3]")
    idx = grasp_object.detach().cpu().numpy()
    if len(idx) and (np.min(idx) < 0 or np.max(idx) >= objects.object_count):
        raise KernelInputError(f"grasp_object: values must be in [0, {objects.object_count - 1}]")
    return _GridSdfFunction.apply(objects, grasp_object, points)
