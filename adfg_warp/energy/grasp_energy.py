"""The grasp energy: every loss term of a batch of grasps on the current ``wp.Tape``, and the filter metrics.

All hand inputs are *world-space* (= the object's canonical frame of each grasp), produced by FK elsewhere
(:class:`~adfg_warp.energy.geometry.HandBatch`):

- ``surface_points [B, P] vec3`` — hand surface points (object-SDF penetration, self-penetration),
- ``link_X_world [B, L] transform`` — link poses (hand-primitive SDFs),
- ``anchor_func [B, Af] vec3`` — functional anchors of all functional fingers (CSR ``anchor_func_offsets``),
- ``anchor_grasp [B, Ag] vec3`` — grasping-part anchors, ``contact_points [B, K] vec3`` — contact candidates.

:class:`GraspEnergy` owns reusable buffers and writes each term's weighted value into its column of one per-grasp
energy buffer ``energy [B, term_count]`` (columns :data:`~adfg_warp.energy.config.TERM_NAMES`), then ``total [B]``.
An optimizer loops::

    energy = GraspEnergy(objects, hand, grasp_count=B, weights=..., options=...)
    for step in range(steps):
        tape = wp.Tape()
        with tape:
            fk(...)                       # writes surface_points, link_X_world, anchors, contacts
            total = energy.evaluate(batch)
        tape.backward(grads={total: ones})  # per-grasp gradients, all grasps at once
        ...; tape.zero()
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from adfg_warp.energy.config import (
    CONTACT_QUERIES,
    OPTIONS_SECTION,
    TERM_NAMES,
    TERM_WEIGHT,
    LossOptions,
    LossWeights,
    default_loss_config,
    term_column,
)
from adfg_warp.energy.geometry import HandBatch, HandGeometry
from adfg_warp.energy.opposition import OppositionContact
from adfg_warp.energy.penetration import primitive_penetration_depth
from adfg_warp.energy.queries import check_array, exact_penetration_depth
from adfg_warp.errors import KernelInputError
from adfg_warp.kernels import chamfer as chamfer_kernels
from adfg_warp.kernels import primitives as prim_kernels
from adfg_warp.kernels import reduce as reduce_kernels
from adfg_warp.kernels import sdf as sdf_kernels
from adfg_warp.kernels import wrench as wrench_kernels
from adfg_warp.objects.model import ObjectModel

CONTACT_MIN_DIST = 1.0e-6
"""Contacts nearer the surface than this [m] take the face normal (kernels/wrench.py ``min_dist``)."""


@dataclass(frozen=True)
class _ChamferSet:
    """Inputs and buffers of one Chamfer term: object point sets × anchor groups (kernels/chamfer.py)."""

    set_offsets: wp.array
    """CSR offsets of the object sets, shape [O+1], int32."""
    set_points: wp.array
    """Object set points [m], shape [M], vec3."""
    set_max: int
    """Largest set of any object (≥ 1): the padded object axis of the object → hand buffers."""
    group_offsets: wp.array
    """CSR offsets of the anchor groups, shape [F+1], int32."""
    group_count: int
    h2o_index: wp.array
    """Nearest set point of each anchor, shape [B, A], int32 (a search result: no gradient)."""
    o2h_index: wp.array
    """Nearest anchor of each set point per group, shape [B, F, set_max], int32."""
    h2o_sq: wp.array
    h2o_dist: wp.array
    """Hand → object squared / plain distances [m²] / [m], shape [B, A]."""
    o2h_sq: wp.array
    o2h_dist: wp.array
    """Object → hand squared / plain distances, shape [B, F, set_max]."""
    chamfer_out: wp.array
    """CD per (grasp, group) [m²], shape [B, F]."""
    d_h2o_out: wp.array
    d_o2h_out: wp.array
    """Mean hand → object / object → hand distance per (grasp, group) [m], shape [B, F]."""

    @classmethod
    def allocate(cls, B: int, anchor_count: int, set_offsets, set_points, set_max: int, group_offsets,
                 group_count: int, device) -> _ChamferSet:
        A = max(anchor_count, 1)

        def buf(*shape):
            return wp.zeros(shape, dtype=float, device=device, requires_grad=True)

        return cls(set_offsets=set_offsets, set_points=set_points, set_max=set_max, group_offsets=group_offsets,
                   group_count=group_count,
                   h2o_index=wp.zeros((B, A), dtype=wp.int32, device=device),
                   o2h_index=wp.zeros((B, group_count, set_max), dtype=wp.int32, device=device),
                   h2o_sq=buf(B, A), h2o_dist=buf(B, A), o2h_sq=buf(B, group_count, set_max),
                   o2h_dist=buf(B, group_count, set_max), chamfer_out=buf(B, group_count),
                   d_h2o_out=buf(B, group_count), d_o2h_out=buf(B, group_count))

    def float_buffers(self) -> list[wp.array]:
        return [self.chamfer_out, self.d_h2o_out, self.d_o2h_out, self.h2o_sq, self.h2o_dist, self.o2h_sq,
                self.o2h_dist]


class GraspEnergy:
    """All loss terms of a batch with reusable buffers; :meth:`evaluate` launches on the current tape.

    Buffers (all device arrays, owned here, overwritten by every call): ``energy [B, T]`` (weighted, columns
    :data:`TERM_NAMES`), ``total [B]``, ``values[term] [B]`` (unweighted), ``chamfer_func [B, F]`` (L_F of every
    finger), ``d_func [B, F]`` / ``d_grasp [B]`` (hand→object mean nearest distance [m]), ``ip_depth [B, C]``,
    ``sp_depth [B, S]`` (deepest points [m]).

    ``weights`` / ``options`` default to the packaged loss configuration (:func:`default_loss_config`); both are
    fixed for the life of the energy.
    """

    def __init__(
        self,
        objects: ObjectModel,
        hand: HandGeometry,
        grasp_count: int,
        *,
        weights: LossWeights | None = None,
        options: LossOptions | None = None,
    ):
        if grasp_count < 1:
            raise KernelInputError(f"GraspEnergy: grasp_count={grasp_count}; use ≥ 1")
        if str(hand.device) != str(objects.device):
            raise KernelInputError(f"GraspEnergy: hand on {hand.device} but objects on {objects.device}; use one "
                                   "device")
        self.objects = objects
        self.hand = hand
        self.grasp_count = B = int(grasp_count)
        self.weights = weights or default_loss_config().weights
        self.options = options or default_loss_config().options
        _check_options(self.options)
        self.device = d = objects.device
        F = hand.finger_count
        self.func_max = int(max(objects.set_sizes("func").max(), 1))
        self.grasp_max = int(max(objects.set_sizes("grasp").max(), 1))
        self.empty_func = np.flatnonzero(objects.set_sizes("func") == 0)
        self.empty_grasp = np.flatnonzero(objects.set_sizes("grasp") == 0)

        def buf(*shape, dtype=float):
            return wp.zeros(shape, dtype=dtype, device=d, requires_grad=True)

        self.energy = buf(B, len(TERM_NAMES))
        self.total = buf(B)
        self.values = {t: buf(B) for t in TERM_NAMES}
        self._func = _ChamferSet.allocate(B, hand.anchor_func_count, objects.func_offsets, objects.func_points,
                                          self.func_max, hand.anchor_func_offsets, F, d)
        self._grasp_offsets = wp.array([0, hand.anchor_grasp_count], dtype=wp.int32, device=d)
        self._grasp = _ChamferSet.allocate(B, hand.anchor_grasp_count, objects.grasp_offsets, objects.grasp_points,
                                           self.grasp_max, self._grasp_offsets, 1, d)
        self.chamfer_func, self.d_func, self.d_func_o2h = (self._func.chamfer_out, self._func.d_h2o_out,
                                                           self._func.d_o2h_out)
        self.chamfer_grasp, self.d_grasp, self.d_grasp_o2h = (self._grasp.chamfer_out, self._grasp.d_h2o_out,
                                                              self._grasp.d_o2h_out)
        self.wrench_force, self.wrench_torque = buf(B, dtype=wp.vec3), buf(B, dtype=wp.vec3)
        self._grasp_group = wp.zeros(B, dtype=wp.int32, device=d)
        K = max(hand.contact_count, 1)
        self._normals, self._torques, self._cdist = buf(B, K, dtype=wp.vec3), buf(B, K, dtype=wp.vec3), buf(B, K)
        self._closest = buf(B, K, dtype=wp.vec3)
        self.ip_partial, self.ip_depth = buf(B, hand.prim_count), buf(B, hand.prim_count)
        S = max(hand.sp_pair.shape[0], 1)
        self.sp_partial, self.sp_depth = buf(B, S), buf(B, S)
        # culling tables (unrecorded, no gradient): per-link point spheres and the active (pair / primitive) flags
        self.link_center = wp.zeros((B, hand.link_count), dtype=wp.vec3, device=d)
        self.link_radius = wp.zeros((B, hand.link_count), dtype=float, device=d)
        self.sp_active = wp.zeros((B, S), dtype=wp.int32, device=d)
        self.ip_active = wp.zeros((B, hand.prim_count), dtype=wp.int32, device=d)
        self.pen_depth = buf(B, max(hand.surface_count, 1))
        self.opposition: OppositionContact | None = None
        """The opposition-contact term's buffers, made on the first batch that carries its weights (off by default)."""
        self._aliases: dict = {}
        self._internal = [self.energy, self.total, *self.values.values(), *self._func.float_buffers(),
                          *self._grasp.float_buffers(), self._normals, self._closest, self._torques, self._cdist,
                          self.wrench_force, self.wrench_torque, self.ip_partial, self.ip_depth, self.sp_partial,
                          self.sp_depth, self.pen_depth]

    def _no_grad_alias(self, a: wp.array) -> wp.array:
        """A ``requires_grad=False`` view of ``a``'s memory (cached; creating it allocates nothing, so it is safe
        inside a CUDA graph capture). Kernels read it where no gradient should flow, which saves adjoint atomics."""
        key = (a.ptr, tuple(a.shape), a.dtype)
        entry = self._aliases.get(key)
        if entry is None:
            alias = wp.array(ptr=a.ptr, dtype=a.dtype, shape=a.shape, strides=a.strides, device=a.device,
                             requires_grad=False)
            entry = self._aliases[key] = (alias, a)  # the owner stays alive while its alias is cached
        return entry[0]

    # ------------------------------------------------------------------ checks
    def check(self, batch: HandBatch) -> None:
        """Raise :class:`KernelInputError` when ``batch`` does not match this energy's sizes, dtypes or device."""
        B, h = self.grasp_count, self.hand
        spec = {
            "grasp_object": (wp.int32, (B,)),
            "surface_points": (wp.vec3, (B, h.surface_count)),
            "link_X_world": (wp.transform, (B, h.link_count)),
            "anchor_func": (wp.vec3, (B, h.anchor_func_count)),
            "anchor_grasp": (wp.vec3, (B, h.anchor_grasp_count)),
            "contact_points": (wp.vec3, (B, h.contact_count)),
            "grasp_finger": (wp.int32, (B,)),
        }
        if batch.patch_weight is not None:  # the opposition term (off by default)
            spec.update(patch_link=(wp.int32, (B,)), patch_weight=(wp.float32, (B,)))
        for name, (dtype, shape) in spec.items():
            check_array(f"HandBatch.{name}", getattr(batch, name), dtype, shape, self.device)

    def check_objects(self, grasp_object: wp.array, weights: LossWeights | None = None) -> None:
        """Host-side check that every grasp names a valid object with non-empty affordance sets for the Chamfer
        terms of non-zero weight (``weights``: this energy's by default); one sync."""
        weights = weights or self.weights
        idx = grasp_object.numpy()
        O = self.objects.object_count
        if idx.min() < 0 or idx.max() >= O:
            raise KernelInputError(f"grasp_object: values must be in [0, {O - 1}], got range [{idx.min()}, "
                                   f"{idx.max()}]")
        for name, empty in (("func", self.empty_func), ("grasp", self.empty_grasp)):
            bad = np.intersect1d(np.unique(idx), empty)
            if len(bad) and weights.of(name) != 0.0:
                names = ", ".join(self.objects.names[i] for i in bad[:5])
                raise KernelInputError(
                    f"grasp_object: object(s) {names} have an empty {name} affordance set (no "
                    f"{'FUNCTIONAL' if name == 'func' else 'GRASP'} face labels); label the asset's faces or "
                    f"set {TERM_WEIGHT[name]}=0"
                )

    # ------------------------------------------------------------------ terms
    def evaluate(self, batch: HandBatch, *, check: bool = True) -> wp.array:
        """Launch every term with a non-zero weight; returns ``total [B]`` (also fills ``energy``, ``values``).

        ``check=True`` validates shapes and, with one host sync, the object indices (turn off inside a tight loop
        after the first call).
        """
        return self._evaluate(batch, self.weights, check)

    def _evaluate(self, batch: HandBatch, w: LossWeights, check: bool) -> wp.array:
        if check:
            self.check(batch)
            self.check_objects(batch.grasp_object, w)
        for a in self._internal:
            a.zero_()
            a.grad.zero_()
        if w.lambda_f != 0.0:
            self.func_chamfer(batch, w)
        if w.lambda_g != 0.0:
            self.grasp_chamfer(batch, w)
        if w.lambda_fc != 0.0 or w.lambda_contact != 0.0:
            self.force_closure(batch, w)
        if w.lambda_ip != 0.0:
            self.hand_part_penetration(batch, w)
        if w.lambda_pen != 0.0:
            self.object_penetration(batch, w)
        if w.lambda_sp != 0.0:
            self.self_penetration(batch, w)
        wp.launch(reduce_kernels.energy_total_kernel, dim=self.grasp_count, inputs=[self.energy],
                  outputs=[self.total], device=self.device)
        if batch.patch_weight is not None:
            if self.opposition is None:  # the eager step before any graph capture allocates it
                self.opposition = OppositionContact(self.objects, self.hand, self.grasp_count)
            self.opposition.add(batch, self.options.opposition_target, self.total)
        return self.total

    def _chamfer(self, batch: HandBatch, anchors: wp.array, s: _ChamferSet) -> None:
        B, d = self.grasp_count, self.device
        A = anchors.shape[1]
        if A > 0:
            # searches are unrecorded (indices carry no gradient); the distance kernels are recorded
            wp.launch(chamfer_kernels.nearest_set_point_kernel, dim=(B, A),
                      inputs=[s.set_offsets, s.set_points, batch.grasp_object, anchors], outputs=[s.h2o_index],
                      device=d, record_tape=False)
            wp.launch(chamfer_kernels.hand_to_object_kernel, dim=(B, A),
                      inputs=[s.set_points, anchors, s.h2o_index], outputs=[s.h2o_sq, s.h2o_dist], device=d)
        wp.launch(chamfer_kernels.nearest_anchor_kernel, dim=(B, s.group_count, s.set_max),
                  inputs=[s.set_offsets, s.set_points, s.group_offsets, batch.grasp_object, anchors],
                  outputs=[s.o2h_index], device=d, record_tape=False)
        wp.launch(chamfer_kernels.object_to_hand_kernel, dim=(B, s.group_count, s.set_max),
                  inputs=[s.set_offsets, s.set_points, batch.grasp_object, anchors, s.o2h_index],
                  outputs=[s.o2h_sq, s.o2h_dist], device=d)
        wp.launch(chamfer_kernels.chamfer_reduce_kernel, dim=(B, s.group_count),
                  inputs=[s.set_offsets, s.group_offsets, batch.grasp_object, s.h2o_sq, s.h2o_dist, s.o2h_sq,
                          s.o2h_dist],
                  outputs=[s.chamfer_out, s.d_h2o_out, s.d_o2h_out], device=d)

    def func_chamfer(self, batch: HandBatch, weights: LossWeights) -> None:
        """L_F per finger into ``chamfer_func [B, F]``; the grasp's own finger (``grasp_finger``) into ``energy``."""
        self._chamfer(batch, batch.anchor_func, self._func)
        wp.launch(chamfer_kernels.select_group_energy_kernel, dim=self.grasp_count,
                  inputs=[self.chamfer_func, batch.grasp_finger, weights.lambda_f, term_column("func")],
                  outputs=[self.values["func"], self.energy], device=self.device)

    def grasp_chamfer(self, batch: HandBatch, weights: LossWeights) -> None:
        """L_G into ``chamfer_grasp [B, 1]`` and ``energy``."""
        self._chamfer(batch, batch.anchor_grasp, self._grasp)
        wp.launch(chamfer_kernels.select_group_energy_kernel, dim=self.grasp_count,
                  inputs=[self.chamfer_grasp, self._grasp_group, weights.lambda_g, term_column("grasp")],
                  outputs=[self.values["grasp"], self.energy], device=self.device)

    def force_closure(self, batch: HandBatch, weights: LossWeights) -> None:
        """L_FC = ‖G c‖ and the mean contact distance into ``energy``."""
        B, d, o = self.grasp_count, self.device, self.objects
        if self.hand.contact_count == 0:
            return
        # Normals and nearest points are constants of the energy: launched outside the tape's record.
        opt = self.options
        if opt.contact_query == "grid":
            wp.launch(wrench_kernels.contact_query_grid_kernel, dim=(B, self.hand.contact_count),
                      inputs=[o.mesh_id, o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res, opt.contact_max_dist,
                              CONTACT_MIN_DIST, opt.contact_grid_fd_cells, opt.contact_grid_max_depth_cells,
                              batch.grasp_object, batch.contact_points],
                      outputs=[self._closest, self._normals], device=d, record_tape=False)
        else:
            wp.launch(wrench_kernels.contact_query_mesh_kernel, dim=(B, self.hand.contact_count),
                      inputs=[o.mesh_id, o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res, opt.contact_max_dist,
                              CONTACT_MIN_DIST, batch.grasp_object, batch.contact_points],
                      outputs=[self._closest, self._normals], device=d, record_tape=False)
        wp.launch(wrench_kernels.contact_wrench_kernel, dim=(B, self.hand.contact_count),
                  inputs=[o.com, batch.grasp_object, batch.contact_points, self._closest, self._normals],
                  outputs=[self._torques, self._cdist], device=d)
        wp.launch(wrench_kernels.wrench_sum_kernel, dim=B,
                  inputs=[self._normals, self._torques, self._cdist, weights.lambda_contact, term_column("contact")],
                  outputs=[self.wrench_force, self.wrench_torque, self.values["contact"], self.energy], device=d)
        wp.launch(wrench_kernels.force_closure_kernel, dim=B,
                  inputs=[self.wrench_force, self.wrench_torque, opt.fc_eps, weights.lambda_fc, term_column("fc")],
                  outputs=[self.values["fc"], self.energy], device=d)

    def hand_part_penetration(self, batch: HandBatch, weights: LossWeights) -> None:
        """L_IP = Σ_{object points} Σ_{primitives} −min(SDF_prim, 0) into ``energy``; deepest points in ``ip_depth``."""
        B, d, o, h = self.grasp_count, self.device, self.objects, self.hand
        cells = [o.points, o.sdf_origin, o.cell_size, o.cell_res, o.cell_offsets, o.cell_points,
                 h.prim_link, h.prim_type, h.prim_X_link, h.prim_size, batch.grasp_object, batch.link_X_world]
        # unrecorded scan flags the primitives with an object point inside; only those run (and replay) the loop
        wp.launch(prim_kernels.hand_part_penetration_scan_kernel, dim=(B, h.prim_count), inputs=cells,
                  outputs=[self.ip_active], device=d, record_tape=False)
        wp.launch(prim_kernels.hand_part_penetration_active_kernel, dim=(B, h.prim_count),
                  inputs=[*cells, self.ip_active], outputs=[self.ip_partial, self.ip_depth], device=d)
        wp.launch(reduce_kernels.row_sum_energy_kernel, dim=B,
                  inputs=[self.ip_partial, 1.0, weights.lambda_ip, term_column("ip")],
                  outputs=[self.values["ip"], self.energy], device=d)

    def object_penetration(self, batch: HandBatch, weights: LossWeights) -> None:
        """Σ_{hand surface points} relu(−SDF_object) from the dense grid into ``energy``."""
        B, d, o = self.grasp_count, self.device, self.objects
        if self.hand.surface_count == 0:
            return
        wp.launch(sdf_kernels.grid_penetration_kernel, dim=(B, self.hand.surface_count),
                  inputs=[o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res, batch.grasp_object, batch.surface_points],
                  outputs=[self.pen_depth], device=d)
        wp.launch(reduce_kernels.row_sum_energy_kernel, dim=B,
                  inputs=[self.pen_depth, 1.0, weights.lambda_pen, term_column("pen")],
                  outputs=[self.values["pen"], self.energy], device=d)

    def self_penetration(self, batch: HandBatch, weights: LossWeights) -> None:
        """L_SP = Σ_{(c, l) ∈ sp_pair} Σ_{x on link l} −min(SDF_c(x), 0) into ``energy``; depths in ``sp_depth``."""
        B, d, h = self.grasp_count, self.device, self.hand
        if h.sp_pair.shape[0] == 0:
            return
        S = h.sp_pair.shape[0]
        model = [h.prim_link, h.prim_type, h.prim_X_link, h.prim_size, h.sp_pair, h.link_point_offsets,
                 h.link_point_index]
        scan_points = self._no_grad_alias(batch.surface_points)
        # culling (unrecorded): link point spheres vs primitive bounding spheres, then a scan that flags the pairs
        # with a point inside; only flagged pairs run the differentiable loop
        wp.launch(prim_kernels.link_point_bounds_kernel, dim=(B, h.link_count),
                  inputs=[h.link_point_offsets, h.link_point_index, scan_points],
                  outputs=[self.link_center, self.link_radius], device=d, record_tape=False)
        wp.launch(prim_kernels.self_penetration_scan_kernel, dim=(B, S),
                  inputs=[*model, batch.link_X_world, scan_points, self.link_center, self.link_radius],
                  outputs=[self.sp_active], device=d, record_tape=False)
        wp.launch(prim_kernels.self_penetration_active_kernel, dim=(B, S),
                  inputs=[*model, batch.link_X_world, batch.surface_points, scan_points, self.sp_active],
                  outputs=[self.sp_partial, self.sp_depth], device=d)
        wp.launch(reduce_kernels.row_sum_energy_kernel, dim=B,
                  inputs=[self.sp_partial, 1.0, weights.lambda_sp, term_column("sp")],
                  outputs=[self.values["sp"], self.energy], device=d)

    # ------------------------------------------------------------------ metrics
    def metrics(self, batch: HandBatch) -> dict[str, np.ndarray]:
        """Filter metrics per grasp (host arrays; runs every term with unit weights, outside any tape is fine).

        Keys: ``d_F [B, F]`` and ``d_G [B]`` (mean hand→object nearest distance [m], see kernels/chamfer.py),
        ``d_IP [B]`` (max depth [m] of the hand's collision-primitive surfaces inside the object, exact SDF, within
        :data:`~adfg_warp.energy.penetration.D_IP_TOLERANCE` below the truth), ``d_IP_surface [B]`` (the same over
        the hand surface samples only, exact BVH + winding number), ``d_IP_grid [B]`` (the surface samples on the
        grid), ``d_IP_object [B]`` (max depth of object points inside any
        hand primitive), ``d_SP [B]`` (max depth of a hand surface point inside another link's primitive),
        ``L_F [B, F]``, and every term's unweighted value under its :data:`TERM_NAMES` name. Overwrites the
        buffers of the last :meth:`evaluate` (``energy`` then holds the unweighted values).
        """
        self._evaluate(batch, LossWeights.unit(), check=True)
        out = {t: self.values[t].numpy().copy() for t in TERM_NAMES}
        out["L_F"] = self.chamfer_func.numpy().copy()
        out["d_F"] = self.d_func.numpy().copy()
        out["d_G"] = self.d_grasp.numpy()[:, 0].copy()
        out["d_IP_grid"] = self.pen_depth.numpy().max(axis=1) if self.hand.surface_count else np.zeros(self.grasp_count)
        out["d_IP_object"] = self.ip_depth.numpy().max(axis=1)
        out["d_SP"] = self.sp_depth.numpy().max(axis=1) if self.hand.sp_pair.shape[0] else np.zeros(self.grasp_count)
        out["d_IP_surface"] = exact_penetration_depth(self.objects, batch.grasp_object, batch.surface_points,
                                                      max_dist_scale=self.options.exact_max_dist_scale)
        out["d_IP"] = primitive_penetration_depth(self.objects, self.hand, batch.grasp_object, batch.link_X_world,
                                                  max_dist_scale=self.options.exact_max_dist_scale)
        return out


def _check_options(options: LossOptions) -> None:
    if options.contact_query not in CONTACT_QUERIES:
        raise KernelInputError(
            f"LossOptions.contact_query={options.contact_query!r} (configs/synth.yaml: {OPTIONS_SECTION}."
            f"contact_query); use one of {', '.join(CONTACT_QUERIES)}"
        )
    if options.contact_query == "grid" and not options.contact_grid_fd_cells > 0.0:
        raise KernelInputError(
            f"LossOptions.contact_grid_fd_cells={options.contact_grid_fd_cells}; use a positive step in grid cells "
            f"(configs/synth.yaml: {OPTIONS_SECTION}.contact_grid_fd_cells, e.g. 0.5)"
        )
