"""Differentiable Warp forward kinematics of a ``HandModel``: ``q → link transforms → world point sets``.

``HandFK`` owns its output buffers (allocated once per batch size, ``requires_grad``) so an optimizer can call it in a
loop under a ``wp.Tape`` without reallocating::

    fk = HandFK(model, grasp_count)
    with wp.Tape() as tape:
        link_q = fk.forward(q)                    # [B, L] wp.transform
        points, normals = fk.points("surface")   # [B, P] vec3 each
        ... loss from points ...
    tape.backward(loss)                           # q.grad filled

Each buffer is written by one launch per forward; call ``forward`` once per tape (use a second ``HandFK`` when one
tape needs two hand configurations).
"""

from __future__ import annotations

import numpy as np
import warp as wp

from adfg_warp.errors import KernelInputError
from adfg_warp.hands import layout
from adfg_warp.hands.model import POINT_SETS, HandModel
from adfg_warp.kernels import fk as fk_kernels
from adfg_warp.rotations import quat_to_matrix

try:
    from warp._src import context as _warp_context
except ImportError as exc:  # pragma: no cover - guarded by the warp-lang pin in pyproject.toml
    raise ImportError("adfg_warp.hands.fk needs warp-lang 1.19 "
                      "(the active wp.Tape lives in warp._src.context)") from exc


def _check_q(model: HandModel, q: wp.array) -> None:
    if not isinstance(q, wp.array) or q.ndim != 2 or q.dtype != wp.float32:
        raise KernelInputError(f"q: expected a 2-D float32 wp.array [grasp_count, {model.q_width}], got "
                               f"{getattr(q, 'dtype', type(q))} with shape {getattr(q, 'shape', None)}")
    if q.shape[1] != model.q_width:
        raise KernelInputError(f"q: hand {model.spec.name!r} needs {model.q_width} columns "
                               f"({layout.JOINT_START} + {model.dof_count} joints), "
                               f"got {q.shape[1]}")
    if str(q.device) != str(wp.get_device(model.device)):
        raise KernelInputError(f"q: on device {q.device}, the hand model is on {model.device}; "
                               "copy q with wp.clone(q, device=...)")


def per_link_rows(q: wp.array, link_count: int) -> wp.array:
    """``q [B, W]`` seen as ``[B, link_count, W]`` (row ``g`` repeated per link; a stride-0 view, no copy): the
    input of ``kernels/fk.py: fk_link_transforms``."""
    return wp.array(ptr=q.ptr, shape=(q.shape[0], link_count, q.shape[1]), dtype=float, device=q.device,
                    strides=(q.strides[0], 0, q.strides[1]))


def link_transforms(model: HandModel, q: wp.array, link_q_out: wp.array | None = None, *,
                    adj_rows: wp.array | None = None) -> wp.array:
    """Launch FK: ``q [B, 9 + dof]`` → world transforms of every link ``[B, L]`` (``link_q_out`` if given).

    On a tape, the backward writes each (grasp, link)'s gradient to its own row of ``adj_rows`` (float
    ``[B, L, 9 + dof]``; ``HandFK`` owns one, else one is allocated here) and sums the rows into ``q.grad`` in link
    order: no atomics, the same bits every run.
    """
    _check_q(model, q)
    grasp_count, links = q.shape[0], model.link_count
    if link_q_out is None:
        link_q_out = wp.empty((grasp_count, links), dtype=wp.transform, device=model.device,
                              requires_grad=q.requires_grad)
    chain = [model.fk_chain_X, model.fk_chain_type, model.fk_chain_axis, model.fk_chain_dof, model.fk_chain_scale,
             model.fk_chain_offset]
    rows = per_link_rows(q, links)
    wp.launch(fk_kernels.fk_link_transforms, dim=(grasp_count, links), inputs=[*chain, rows], outputs=[link_q_out],
              device=model.device, record_tape=False)
    tape = _active_tape()
    if tape is not None and q.requires_grad and link_q_out.requires_grad:
        shape = (grasp_count, links, q.shape[1])
        if adj_rows is None:
            adj_rows = wp.zeros(shape, dtype=float, device=model.device)
        elif tuple(adj_rows.shape) != shape:
            raise KernelInputError(f"adj_rows: expected shape {shape}, got {tuple(adj_rows.shape)}")

        def backward():
            adj_rows.zero_()
            wp.launch(fk_kernels.fk_link_transforms, dim=(grasp_count, links), inputs=[*chain, rows],
                      outputs=[link_q_out], adj_inputs=[None] * len(chain) + [adj_rows],
                      adj_outputs=[link_q_out.grad], adjoint=True, device=model.device)
            wp.launch(fk_kernels.fk_q_adjoint_sum, dim=(grasp_count, q.shape[1]), inputs=[adj_rows],
                      outputs=[q.grad], device=model.device)

        tape.record_func(backward, [q, link_q_out])
    return link_q_out


def transform_points(link_q: wp.array, point_link: wp.array, point_local: wp.array,
                     point_normal: wp.array | None = None,
                     *, points_out: wp.array | None = None, normals_out: wp.array | None = None,
                     by_link: tuple[wp.array, wp.array] | None = None):
    """World positions ``[B, P]`` (and rotated normals) of link-attached points given link transforms ``[B, L]``.

    ``by_link = (order [P], start [L + 1])`` (the point set's points grouped by link, ``HandModel.point_groups``)
    selects the gather adjoint :func:`~adfg_warp.kernels.fk.fk_points_adjoint` for the tape: no atomics, the same
    bits on every run. Without it the tape uses Warp's generated adjoint.

    Returns ``points_out`` or ``(points_out, normals_out)`` when ``point_normal`` is given.
    """
    grasp_count, count = link_q.shape[0], point_link.shape[0]
    device = link_q.device
    grad = link_q.requires_grad
    if points_out is None:
        points_out = wp.empty((grasp_count, count), dtype=wp.vec3, device=device, requires_grad=grad)
    if point_normal is not None and normals_out is None:
        normals_out = wp.empty((grasp_count, count), dtype=wp.vec3, device=device, requires_grad=grad)
    if count:
        tape = _active_tape()
        custom = by_link is not None and tape is not None and grad and points_out.requires_grad
        if point_normal is None:
            wp.launch(fk_kernels.fk_points, dim=(grasp_count, count), inputs=[point_link, point_local, link_q],
                      outputs=[points_out], device=device, record_tape=not custom)
        else:
            wp.launch(fk_kernels.fk_points_normals, dim=(grasp_count, count),
                      inputs=[point_link, point_local, point_normal, link_q], outputs=[points_out, normals_out],
                      device=device, record_tape=not custom)
        if custom:
            order, start = by_link
            with_normals = point_normal is not None and normals_out.requires_grad
            normal = point_normal if with_normals else point_local
            adj_normals = normals_out.grad if with_normals else points_out.grad

            def backward():
                wp.launch(fk_kernels.fk_points_adjoint, dim=(grasp_count, link_q.shape[1]),
                          inputs=[order, start, point_local, normal, link_q, points_out.grad, adj_normals,
                                  int(with_normals)],
                          outputs=[link_q.grad], device=device)

            recorded = (points_out, normals_out if with_normals else None, link_q)
            tape.record_func(backward, [a for a in recorded if a is not None])
    return points_out if point_normal is None else (points_out, normals_out)


def _active_tape():
    """The ``wp.Tape`` being recorded, or ``None``. Warp keeps it on its runtime (``wp.copy`` reads it there too); the
    FK backward depends on finding it, so a Warp without that attribute fails loudly instead of dropping gradients."""
    runtime = _warp_context.runtime
    return None if runtime is None else runtime.tape


class HandFK:
    """Forward kinematics with persistent output buffers for a fixed ``grasp_count`` (see the module docstring)."""

    def __init__(self, model: HandModel, grasp_count: int, *, requires_grad: bool = True):
        self.model = model
        self.requires_grad = requires_grad
        self.grasp_count = 0
        self._sets: dict[str, tuple[wp.array, wp.array | None]] = {}
        self.resize(grasp_count)

    def resize(self, grasp_count: int) -> None:
        """(Re)allocate the buffers for ``grasp_count`` grasps; a no-op when the size is unchanged."""
        if grasp_count == self.grasp_count:
            return
        if grasp_count <= 0:
            raise KernelInputError(f"HandFK: grasp_count must be > 0, got {grasp_count}")
        self.grasp_count = int(grasp_count)
        self.link_q = wp.zeros((self.grasp_count, self.model.link_count), dtype=wp.transform, device=self.model.device,
                               requires_grad=self.requires_grad)
        """World transform of every link, shape [grasp_count, link_count]."""
        self.adj_rows = wp.zeros((self.grasp_count, self.model.link_count, self.model.q_width), dtype=float,
                                 device=self.model.device) if self.requires_grad else None
        """Per-(grasp, link) gradient rows of the FK backward (:func:`link_transforms`), [B, L, 9 + dof]."""
        self._sets.clear()

    def forward(self, q: wp.array) -> wp.array:
        """Link transforms ``[B, L]`` of ``q [B, 9 + dof]`` into the owned buffer (resized if B changed)."""
        self.resize(q.shape[0])
        return link_transforms(self.model, q, self.link_q, adj_rows=self.adj_rows)

    def points(self, name: str) -> tuple[wp.array, wp.array | None]:
        """World points ``[B, P]`` and normals ``[B, P]`` (``None`` for sets without normals) of a model point set,
        from the transforms of the last :meth:`forward`. Names: ``adfg_warp.hands.model.POINT_SETS``."""
        link, local, normal = self.model.point_set(name)
        if name not in self._sets:
            count = link.shape[0]
            def make(count=count):
                return wp.zeros((self.grasp_count, count), dtype=wp.vec3, device=self.model.device,
                                requires_grad=self.requires_grad)
            self._sets[name] = (make(), make() if normal is not None else None)
        points_out, normals_out = self._sets[name]
        transform_points(self.link_q, link, local, normal, points_out=points_out, normals_out=normals_out,
                         by_link=self.model.point_groups(name))
        return points_out, normals_out


def link_q_to_numpy(link_q: wp.array) -> tuple[np.ndarray, np.ndarray]:
    """Link transforms ``[B, L]`` → positions ``[B, L, 3]`` [m] and rotation matrices ``[B, L, 3, 3]`` (NumPy)."""
    data = link_q.numpy().reshape(link_q.shape[0], link_q.shape[1], 7).astype(np.float64)
    rot = quat_to_matrix(data[..., 3:])
    return data[..., :3], rot


__all__ = ["HandFK", "link_transforms", "transform_points", "link_q_to_numpy", "POINT_SETS"]  # POINT_SETS re-exported
