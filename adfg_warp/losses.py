"""Python API of the grasp loss kernels: per-grasp energy terms on the current ``wp.Tape`` and one-shot metrics.

All hand inputs are *world-space* (= the object's canonical frame of each grasp), produced by FK elsewhere:

- ``surface_points [B, P] vec3`` — hand surface points (object-SDF penetration, self-penetration),
- ``link_X_world [B, L] transform`` — link poses (hand-primitive SDFs),
- ``anchor_func [B, Af] vec3`` — functional anchors of all functional fingers (CSR ``anchor_func_offsets``),
- ``anchor_grasp [B, Ag] vec3`` — grasping-part anchors, ``contact_points [B, K] vec3`` — contact candidates.

:class:`GraspEnergy` owns reusable buffers and writes each term's weighted value into its column of one per-grasp
energy buffer ``energy [B, term_count]`` (columns :data:`TERM_NAMES`), then ``total [B]``. An optimizer loops::

    energy = GraspEnergy(objects, hand, grasp_count=B)
    for step in range(steps):
        tape = wp.Tape()
        with tape:
            fk(...)                       # writes surface_points, link_X_world, anchors, contacts
            total = energy.evaluate(batch)
        tape.backward(grads={total: ones})  # per-grasp gradients, all grasps at once
        ...; tape.zero()
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import warp as wp

from adfg_warp.config import load_stage_config
from adfg_warp.errors import KernelInputError
from adfg_warp.kernels import chamfer as chamfer_kernels
from adfg_warp.kernels import primitives as prim_kernels
from adfg_warp.kernels import reduce as reduce_kernels
from adfg_warp.kernels import sdf as sdf_kernels
from adfg_warp.kernels import wrench as wrench_kernels
from adfg_warp.objects.model import ObjectModel

TERM_NAMES = ("func", "grasp", "fc", "contact", "ip", "pen", "sp")
"""Columns of the energy buffer: functional Chamfer L_F, grasp Chamfer L_G, force closure L_FC, mean contact
distance, hand-part SDF at object points L_IP, object-grid SDF at hand points (penetration), self-penetration L_SP."""

TERM_WEIGHT = {
    "func": "lambda_f",
    "grasp": "lambda_g",
    "fc": "lambda_fc",
    "contact": "lambda_contact",
    "ip": "lambda_ip",
    "pen": "lambda_pen",
    "sp": "lambda_sp",
}
"""Config key of each term's weight in ``configs/losses.yaml``."""


def term_column(name: str) -> int:
    """Column of term ``name`` in the energy buffer."""
    return TERM_NAMES.index(name)


@dataclass(frozen=True)
class LossWeights:
    """Weights of the energy terms (``configs/losses.yaml: weights``); a zero weight skips the term's kernels."""

    lambda_f: float = 1000.0
    lambda_g: float = 100.0
    lambda_fc: float = 1.0
    lambda_contact: float = 10.0
    lambda_ip: float = 100.0
    lambda_pen: float = 100.0
    lambda_sp: float = 10.0

    def of(self, term: str) -> float:
        return float(getattr(self, TERM_WEIGHT[term]))


@dataclass(frozen=True)
class LossOptions:
    """Numerical options (``configs/losses.yaml: options``)."""

    fc_eps: float = 1.0e-6
    """Smoothing of ``‖G c‖``: ``sqrt(‖G c‖² + eps²)`` (differentiable at 0)."""
    contact_max_dist: float = 1.0
    """BVH search radius [m] of exact contact-candidate queries; farther contacts get no normal and distance 0."""
    contact_query: str = "grid"
    """Nearest surface point / normal of the contact candidates: ``"grid"`` (from the dense SDF grid: value and
    finite-difference gradient, exact BVH query outside the grid box; approximate, error in docs/kernels.md) or
    ``"mesh"`` (exact BVH + winding number)."""
    contact_grid_fd_cells: float = 0.5
    """Central-difference step of the grid normal, in grid cells (``contact_query: grid``)."""
    contact_grid_max_depth_cells: float = 1.0
    """Grid mode: contacts deeper inside the object than this many cells use the exact query (near the medial axis
    the grid's nearest point is unreliable)."""
    exact_max_dist_scale: float = 2.0
    """Exact SDF metric queries search ``scale × object extent`` (inside points are always found)."""


def load_loss_config(user_file: str | Path | None = None, overrides: list[str] | None = None) -> tuple[LossWeights, LossOptions]:
    """Weights and options from ``configs/losses.yaml``, a user file and ``key.sub=value`` overrides."""
    cfg = load_stage_config("losses", user_file, overrides)
    kinds = {f.name: f.type for f in fields(LossOptions)}
    options = {k: (str(v) if kinds.get(k) in (str, "str") else float(v)) for k, v in cfg["options"].items()}
    return LossWeights(**{k: float(v) for k, v in cfg["weights"].items()}), LossOptions(**options)


CONTACT_QUERIES = ("grid", "mesh")
"""Values of ``LossOptions.contact_query``."""


@dataclass
class HandGeometry:
    """Static hand arrays the loss kernels read (a subset of ``HandModel``, plus derived culling tables)."""

    link_count: int
    prim_link: wp.array
    """Link of each primitive, shape [C], int32."""
    prim_type: wp.array
    """``PrimType`` per primitive, shape [C], int32."""
    prim_X_link: wp.array
    """Primitive frame in its link frame, shape [C], transform."""
    prim_size: wp.array
    """Primitive sizes, shape [C], vec3 (docs/conventions.md)."""
    sp_pair: wp.array
    """Self-penetration checks ``(primitive c, link l)``: surface points of link l against primitive c, shape [S],
    vec2i; derived from ``prim_pair`` (both directions, de-duplicated)."""
    link_point_offsets: wp.array
    """CSR offsets of surface points per link, shape [L+1], int32."""
    link_point_index: wp.array
    """Surface point indices grouped by link, shape [P], int32."""
    surface_count: int
    anchor_func_offsets: wp.array
    """CSR offsets of the functional anchors per functional finger, shape [F+1], int32."""
    anchor_func_count: int
    anchor_grasp_count: int
    contact_count: int
    finger_count: int
    device: str

    @property
    def prim_count(self) -> int:
        return self.prim_link.shape[0]

    @classmethod
    def from_arrays(
        cls,
        *,
        link_count: int,
        prim_link: np.ndarray,
        prim_type: np.ndarray,
        prim_X_link: np.ndarray,
        prim_size: np.ndarray,
        prim_pair: np.ndarray,
        surface_link: np.ndarray,
        anchor_func_offsets: np.ndarray,
        anchor_grasp_count: int,
        contact_count: int,
        device: str,
    ) -> HandGeometry:
        """Build from host arrays (shapes as in docs/conventions.md; ``prim_X_link`` as [C, 7] p + quat xyzw)."""
        prim_link = np.asarray(prim_link, dtype=np.int32).reshape(-1)
        count = len(prim_link)
        prim_type = np.asarray(prim_type, dtype=np.int32).reshape(-1)
        prim_X_link = np.asarray(prim_X_link, dtype=np.float32).reshape(-1, 7)
        prim_size = np.asarray(prim_size, dtype=np.float32).reshape(-1, 3)
        prim_pair = np.asarray(prim_pair, dtype=np.int32).reshape(-1, 2)
        surface_link = np.asarray(surface_link, dtype=np.int32).reshape(-1)
        offsets = np.asarray(anchor_func_offsets, dtype=np.int32).reshape(-1)
        if count == 0:
            raise KernelInputError("HandGeometry: prim_link is empty; a hand needs at least one collision primitive")
        for name, arr in (("prim_type", prim_type), ("prim_X_link", prim_X_link), ("prim_size", prim_size)):
            if len(arr) != count:
                raise KernelInputError(f"HandGeometry: {name} has {len(arr)} rows but prim_link has {count}")
        if prim_link.min() < 0 or prim_link.max() >= link_count:
            raise KernelInputError(f"HandGeometry: prim_link values must be in [0, {link_count - 1}]")
        if prim_type.min() < 0 or prim_type.max() > 2:
            raise KernelInputError("HandGeometry: prim_type values must be PrimType SPHERE=0, CAPSULE=1, BOX=2")
        if len(prim_pair) and (prim_pair.min() < 0 or prim_pair.max() >= count):
            raise KernelInputError(f"HandGeometry: prim_pair indices must be in [0, {count - 1}]")
        if len(surface_link) and (surface_link.min() < 0 or surface_link.max() >= link_count):
            raise KernelInputError(f"HandGeometry: surface_link values must be in [0, {link_count - 1}]")
        if len(offsets) < 2 or offsets[0] != 0 or np.any(np.diff(offsets) < 0):
            raise KernelInputError("HandGeometry: anchor_func_offsets must be CSR offsets [0, …, Af] with F ≥ 1 fingers")
        order = np.argsort(surface_link, kind="stable").astype(np.int32)
        link_offsets = np.zeros(link_count + 1, dtype=np.int32)
        np.cumsum(np.bincount(surface_link, minlength=link_count), out=link_offsets[1:])
        checks = set()
        for i, j in prim_pair:
            for c, other in ((i, j), (j, i)):
                link = int(prim_link[other])
                if link != int(prim_link[c]) and link_offsets[link + 1] > link_offsets[link]:
                    checks.add((int(c), link))
        sp = np.array(sorted(checks), dtype=np.int32).reshape(-1, 2)

        def arr(a, dtype):
            return wp.array(a, dtype=dtype, device=device)

        return cls(
            link_count=int(link_count),
            prim_link=arr(prim_link, wp.int32),
            prim_type=arr(prim_type, wp.int32),
            prim_X_link=arr(prim_X_link, wp.transform),
            prim_size=arr(prim_size, wp.vec3),
            sp_pair=arr(sp if len(sp) else np.zeros((0, 2), np.int32), wp.vec2i),
            link_point_offsets=arr(link_offsets, wp.int32),
            link_point_index=arr(order if len(order) else np.zeros(1, np.int32), wp.int32),
            surface_count=len(surface_link),
            anchor_func_offsets=arr(offsets, wp.int32),
            anchor_func_count=int(offsets[-1]),
            anchor_grasp_count=int(anchor_grasp_count),
            contact_count=int(contact_count),
            finger_count=len(offsets) - 1,
            device=device,
        )

    @classmethod
    def from_hand_model(cls, model: Any, device: str | None = None) -> HandGeometry:
        """Build from a ``HandModel`` (any object with the docs/conventions.md array names)."""

        def host(name):
            value = getattr(model, name, None)
            if value is None:
                raise KernelInputError(f"HandGeometry.from_hand_model: the hand model has no field {name!r}")
            return value.numpy() if isinstance(value, wp.array) else np.asarray(value)

        return cls.from_arrays(
            link_count=int(model.link_count),
            prim_link=host("prim_link"),
            prim_type=host("prim_type"),
            prim_X_link=host("prim_X_link"),
            prim_size=host("prim_size"),
            prim_pair=host("prim_pair"),
            surface_link=host("surface_link"),
            anchor_func_offsets=host("anchor_func_offsets"),
            anchor_grasp_count=len(host("anchor_grasp_link")),
            contact_count=len(host("contact_link")),
            device=device or str(model.prim_link.device),
        )


@dataclass
class HandBatch:
    """World-space hand data of a batch of grasps (written by FK; read by the loss terms)."""

    grasp_object: wp.array
    """ObjectModel entry of each grasp, shape [B], int32."""
    surface_points: wp.array
    """Hand surface points [m], shape [B, P], vec3."""
    link_X_world: wp.array
    """Link poses, shape [B, L], transform."""
    anchor_func: wp.array
    """Functional anchors of all functional fingers [m], shape [B, Af], vec3."""
    anchor_grasp: wp.array
    """Grasping anchors [m], shape [B, Ag], vec3."""
    contact_points: wp.array
    """Contact candidates [m], shape [B, K], vec3."""
    grasp_finger: wp.array
    """Functional finger (CSR group of ``anchor_func``) each grasp optimizes, shape [B], int32."""

    @property
    def grasp_count(self) -> int:
        return self.grasp_object.shape[0]


class GraspEnergy:
    """All loss terms of a batch with reusable buffers; :meth:`evaluate` launches on the current tape.

    Buffers (all device arrays, owned here, overwritten by every call): ``energy [B, T]`` (weighted, columns
    :data:`TERM_NAMES`), ``total [B]``, ``values[term] [B]`` (unweighted), ``chamfer_func [B, F]`` (L_F of every
    finger), ``d_func [B, F]`` / ``d_grasp [B]`` (hand→object mean nearest distance [m]), ``ip_depth [B, C]``,
    ``sp_depth [B, S]`` (deepest points [m]).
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
            raise KernelInputError(f"GraspEnergy: hand on {hand.device} but objects on {objects.device}; use one device")
        self.objects = objects
        self.hand = hand
        self.grasp_count = B = int(grasp_count)
        self.weights = weights or LossWeights()
        self.options = options or LossOptions()
        if self.options.contact_query not in CONTACT_QUERIES:
            raise KernelInputError(
                f"LossOptions.contact_query={self.options.contact_query!r} (configs/losses.yaml: options."
                f"contact_query); use one of {', '.join(CONTACT_QUERIES)}"
            )
        if self.options.contact_query == "grid" and not self.options.contact_grid_fd_cells > 0.0:
            raise KernelInputError(
                f"LossOptions.contact_grid_fd_cells={self.options.contact_grid_fd_cells}; use a positive step "
                "in grid cells (e.g. 0.5)"
            )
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
        self.chamfer_func = buf(B, F)
        self.d_func = buf(B, F)
        self.d_func_o2h = buf(B, F)
        self.chamfer_grasp = buf(B, 1)
        self.d_grasp = buf(B, 1)
        self.d_grasp_o2h = buf(B, 1)
        self._f_h2o = (buf(B, max(hand.anchor_func_count, 1)), buf(B, max(hand.anchor_func_count, 1)))
        self._f_o2h = (buf(B, F, self.func_max), buf(B, F, self.func_max))
        self._g_h2o = (buf(B, max(hand.anchor_grasp_count, 1)), buf(B, max(hand.anchor_grasp_count, 1)))
        self._g_o2h = (buf(B, 1, self.grasp_max), buf(B, 1, self.grasp_max))
        iz = lambda *shape: wp.zeros(shape, dtype=wp.int32, device=d)  # noqa: E731
        self._f_index = (iz(B, max(hand.anchor_func_count, 1)), iz(B, F, self.func_max))
        self._g_index = (iz(B, max(hand.anchor_grasp_count, 1)), iz(B, 1, self.grasp_max))
        self.wrench_force, self.wrench_torque = buf(B, dtype=wp.vec3), buf(B, dtype=wp.vec3)
        self._grasp_offsets = wp.array([0, hand.anchor_grasp_count], dtype=wp.int32, device=d)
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
        self._aliases: dict = {}
        self._internal = [self.energy, self.total, *self.values.values(), self.chamfer_func, self.d_func,
                          self.d_func_o2h, self.chamfer_grasp, self.d_grasp, self.d_grasp_o2h, *self._f_h2o,
                          *self._f_o2h, *self._g_h2o, *self._g_o2h, self._normals, self._closest, self._torques, self._cdist,
                          self.wrench_force, self.wrench_torque, self.ip_partial, self.ip_depth, self.sp_partial, self.sp_depth, self.pen_depth]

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
        for name, (dtype, shape) in spec.items():
            _check_array(f"HandBatch.{name}", getattr(batch, name), dtype, shape, self.device)

    def check_objects(self, grasp_object: wp.array) -> None:
        """Host-side check that every grasp names a valid object with non-empty affordance sets (one sync)."""
        idx = grasp_object.numpy()
        O = self.objects.object_count
        if idx.min() < 0 or idx.max() >= O:
            raise KernelInputError(f"grasp_object: values must be in [0, {O - 1}], got range [{idx.min()}, {idx.max()}]")
        for name, empty, weight in (("func", self.empty_func, self.weights.lambda_f),
                                    ("grasp", self.empty_grasp, self.weights.lambda_g)):
            bad = np.intersect1d(np.unique(idx), empty)
            if len(bad) and weight != 0.0:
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
        if check:
            self.check(batch)
            self.check_objects(batch.grasp_object)
        for a in self._internal:
            a.zero_()
            a.grad.zero_()
        w = self.weights
        if w.lambda_f != 0.0:
            self.func_chamfer(batch)
        if w.lambda_g != 0.0:
            self.grasp_chamfer(batch)
        if w.lambda_fc != 0.0 or w.lambda_contact != 0.0:
            self.force_closure(batch)
        if w.lambda_ip != 0.0:
            self.hand_part_penetration(batch)
        if w.lambda_pen != 0.0:
            self.object_penetration(batch)
        if w.lambda_sp != 0.0:
            self.self_penetration(batch)
        wp.launch(reduce_kernels.energy_total_kernel, dim=self.grasp_count, inputs=[self.energy],
                  outputs=[self.total], device=self.device)
        return self.total

    def _chamfer(self, batch, anchors, set_offsets, set_points, set_max, finger_offsets, group_count, index, h2o,
                 o2h, chamfer_out, d_out, d_o2h_out):
        B, d = self.grasp_count, self.device
        A = anchors.shape[1]
        h2o_index, o2h_index = index
        if A > 0:
            # searches are unrecorded (indices carry no gradient); the distance kernels are recorded
            wp.launch(chamfer_kernels.nearest_set_point_kernel, dim=(B, A),
                      inputs=[set_offsets, set_points, batch.grasp_object, anchors], outputs=[h2o_index], device=d,
                      record_tape=False)
            wp.launch(chamfer_kernels.hand_to_object_kernel, dim=(B, A),
                      inputs=[set_points, anchors, h2o_index], outputs=list(h2o), device=d)
        wp.launch(chamfer_kernels.nearest_anchor_kernel, dim=(B, group_count, set_max),
                  inputs=[set_offsets, set_points, finger_offsets, batch.grasp_object, anchors],
                  outputs=[o2h_index], device=d, record_tape=False)
        wp.launch(chamfer_kernels.object_to_hand_kernel, dim=(B, group_count, set_max),
                  inputs=[set_offsets, set_points, batch.grasp_object, anchors, o2h_index],
                  outputs=list(o2h), device=d)
        wp.launch(chamfer_kernels.chamfer_reduce_kernel, dim=(B, group_count),
                  inputs=[set_offsets, finger_offsets, batch.grasp_object, h2o[0], h2o[1], o2h[0], o2h[1]],
                  outputs=[chamfer_out, d_out, d_o2h_out], device=d)

    def func_chamfer(self, batch: HandBatch) -> None:
        """L_F per finger into ``chamfer_func [B, F]``; the grasp's own finger (``grasp_finger``) into ``energy``."""
        o = self.objects
        self._chamfer(batch, batch.anchor_func, o.func_offsets, o.func_points, self.func_max,
                      self.hand.anchor_func_offsets, self.hand.finger_count, self._f_index, self._f_h2o, self._f_o2h,
                      self.chamfer_func, self.d_func, self.d_func_o2h)
        wp.launch(chamfer_kernels.select_group_energy_kernel, dim=self.grasp_count,
                  inputs=[self.chamfer_func, batch.grasp_finger, self.weights.lambda_f, term_column("func")],
                  outputs=[self.values["func"], self.energy], device=self.device)

    def grasp_chamfer(self, batch: HandBatch) -> None:
        """L_G into ``chamfer_grasp [B, 1]`` and ``energy``."""
        o = self.objects
        self._chamfer(batch, batch.anchor_grasp, o.grasp_offsets, o.grasp_points, self.grasp_max,
                      self._grasp_offsets, 1, self._g_index, self._g_h2o, self._g_o2h, self.chamfer_grasp, self.d_grasp,
                      self.d_grasp_o2h)
        wp.launch(chamfer_kernels.select_group_energy_kernel, dim=self.grasp_count,
                  inputs=[self.chamfer_grasp, self._grasp_group, self.weights.lambda_g, term_column("grasp")],
                  outputs=[self.values["grasp"], self.energy], device=self.device)

    def force_closure(self, batch: HandBatch) -> None:
        """L_FC = ‖G c‖ and the mean contact distance into ``energy``."""
        B, d, o = self.grasp_count, self.device, self.objects
        if self.hand.contact_count == 0:
            return
        # Normals and nearest points are constants of the energy: launched outside the tape's record.
        opt = self.options
        if opt.contact_query == "grid":
            wp.launch(wrench_kernels.contact_query_grid_kernel, dim=(B, self.hand.contact_count),
                      inputs=[o.mesh_id, o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res, opt.contact_max_dist,
                              1.0e-6, opt.contact_grid_fd_cells, opt.contact_grid_max_depth_cells,
                              batch.grasp_object, batch.contact_points],
                      outputs=[self._closest, self._normals], device=d, record_tape=False)
        else:
            wp.launch(wrench_kernels.contact_normal_grid_kernel, dim=(B, self.hand.contact_count),
                      inputs=[o.mesh_id, o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res, opt.contact_max_dist,
                              1.0e-6, batch.grasp_object, batch.contact_points],
                      outputs=[self._closest, self._normals], device=d, record_tape=False)
        wp.launch(wrench_kernels.contact_wrench_kernel, dim=(B, self.hand.contact_count),
                  inputs=[o.com, batch.grasp_object, batch.contact_points, self._closest, self._normals],
                  outputs=[self._torques, self._cdist], device=d)
        wp.launch(wrench_kernels.wrench_sum_kernel, dim=B,
                  inputs=[self._normals, self._torques, self._cdist, self.weights.lambda_contact,
                          term_column("contact")],
                  outputs=[self.wrench_force, self.wrench_torque, self.values["contact"], self.energy], device=d)
        wp.launch(wrench_kernels.force_closure_kernel, dim=B,
                  inputs=[self.wrench_force, self.wrench_torque, self.options.fc_eps, self.weights.lambda_fc,
                          term_column("fc")],
                  outputs=[self.values["fc"], self.energy], device=d)

    def hand_part_penetration(self, batch: HandBatch) -> None:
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
                  inputs=[self.ip_partial, 1.0, self.weights.lambda_ip, term_column("ip")],
                  outputs=[self.values["ip"], self.energy], device=d)

    def object_penetration(self, batch: HandBatch) -> None:
        """Σ_{hand surface points} relu(−SDF_object) from the dense grid into ``energy``."""
        B, d, o = self.grasp_count, self.device, self.objects
        if self.hand.surface_count == 0:
            return
        wp.launch(sdf_kernels.grid_penetration_kernel, dim=(B, self.hand.surface_count),
                  inputs=[o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res, batch.grasp_object, batch.surface_points],
                  outputs=[self.pen_depth], device=d)
        wp.launch(reduce_kernels.row_sum_energy_kernel, dim=B,
                  inputs=[self.pen_depth, 1.0, self.weights.lambda_pen, term_column("pen")],
                  outputs=[self.values["pen"], self.energy], device=d)

    def self_penetration(self, batch: HandBatch) -> None:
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
                  inputs=[self.sp_partial, 1.0, self.weights.lambda_sp, term_column("sp")],
                  outputs=[self.values["sp"], self.energy], device=d)

    # ------------------------------------------------------------------ metrics
    def metrics(self, batch: HandBatch) -> dict[str, np.ndarray]:
        """Filter metrics per grasp (host arrays; runs all terms, outside any tape is fine).

        Keys: ``d_F [B, F]`` and ``d_G [B]`` (mean hand→object nearest distance [m], see kernels/chamfer.py),
        ``d_IP [B]`` (max depth [m] of hand surface points inside the object, exact BVH + winding number),
        ``d_IP_grid [B]`` (the same from the grid), ``d_IP_object [B]`` (max depth of object points inside any
        hand primitive), ``d_SP [B]`` (max depth of a hand surface point inside another link's primitive),
        ``L_F [B, F]``, and every term's unweighted value under its :data:`TERM_NAMES` name.
        """
        saved = self.weights
        self.weights = LossWeights(**{f.name: 1.0 for f in fields(LossWeights)})
        try:
            self.evaluate(batch)
        finally:
            self.weights = saved
        out = {t: self.values[t].numpy().copy() for t in TERM_NAMES}
        out["L_F"] = self.chamfer_func.numpy().copy()
        out["d_F"] = self.d_func.numpy().copy()
        out["d_G"] = self.d_grasp.numpy()[:, 0].copy()
        out["d_IP_grid"] = self.pen_depth.numpy().max(axis=1) if self.hand.surface_count else np.zeros(self.grasp_count)
        out["d_IP_object"] = self.ip_depth.numpy().max(axis=1)
        out["d_SP"] = self.sp_depth.numpy().max(axis=1) if self.hand.sp_pair.shape[0] else np.zeros(self.grasp_count)
        out["d_IP"] = exact_penetration_depth(self.objects, batch.grasp_object, batch.surface_points,
                                              max_dist_scale=self.options.exact_max_dist_scale)
        return out


# ---------------------------------------------------------------------- one-shot helpers
def _check_array(name: str, a: Any, dtype, shape: tuple, device: str) -> None:
    if not isinstance(a, wp.array):
        raise KernelInputError(f"{name}: expected a wp.array, got {type(a).__name__}")
    if a.dtype != dtype:
        raise KernelInputError(f"{name}: dtype {wp.types.type_repr(a.dtype)}, expected {wp.types.type_repr(dtype)}")
    if tuple(a.shape) != tuple(shape):
        raise KernelInputError(f"{name}: shape {tuple(a.shape)}, expected {tuple(shape)}")
    if str(a.device) != str(device):
        raise KernelInputError(f"{name}: on device {a.device}, expected {device}; move it with .to({device!r})")


def _check_object_index(objects: ObjectModel, grasp_object: wp.array) -> np.ndarray:
    _check_array("grasp_object", grasp_object, wp.int32, (grasp_object.shape[0],), objects.device)
    idx = grasp_object.numpy()
    if len(idx) and (idx.min() < 0 or idx.max() >= objects.object_count):
        raise KernelInputError(f"grasp_object: values must be in [0, {objects.object_count - 1}]")
    return idx


def exact_object_sdf(objects: ObjectModel, grasp_object: wp.array, points: wp.array, *,
                     max_dist_scale: float = 2.0) -> np.ndarray:
    """Exact SDF [m] of world points ``[B, P]`` in each grasp's object (BVH + winding number), host ``[B, P]``.

    Points farther than ``max_dist_scale × extent`` from the surface report that bound (positive).
    """
    sdf, _ = _exact(objects, grasp_object, points, max_dist_scale)
    return sdf.numpy()


def exact_penetration_depth(objects: ObjectModel, grasp_object: wp.array, points: wp.array, *,
                            max_dist_scale: float = 2.0, cull_cells: float | None = 2.0) -> np.ndarray:
    """d_IP per grasp: max depth [m] of ``points [B, P]`` inside the object (0 when none is inside), host [B].

    ``cull_cells``: points the SDF grid puts more than this many cells outside skip the exact query (the grid's
    error is below half a cell, tests/kernels); ``None`` queries every point exactly.
    """
    if points.shape[1] == 0:
        return np.zeros(points.shape[0])
    if cull_cells is None:
        _, depth = _exact(objects, grasp_object, points, max_dist_scale)
    else:
        _check_object_index(objects, grasp_object)
        _check_array("points", points, wp.vec3, (grasp_object.shape[0], points.shape[1]), objects.device)
        depth = wp.zeros(points.shape, dtype=float, device=objects.device)
        max_dist = float(max_dist_scale * objects.host["extent"].max() + 1e-3)
        wp.launch(sdf_kernels.exact_depth_culled_kernel, dim=points.shape,
                  inputs=[objects.mesh_id, objects.sdf_values, objects.sdf_origin, objects.sdf_cell, objects.sdf_res,
                          max_dist, float(cull_cells), grasp_object, points],
                  outputs=[depth], device=objects.device)
    out = wp.zeros(points.shape[0], dtype=float, device=objects.device)
    wp.launch(reduce_kernels.row_max_kernel, dim=points.shape[0], inputs=[depth], outputs=[out], device=objects.device)
    return out.numpy()


def _exact(objects, grasp_object, points, max_dist_scale):
    _check_object_index(objects, grasp_object)
    _check_array("points", points, wp.vec3, (grasp_object.shape[0], points.shape[1]), objects.device)
    max_dist = float(max_dist_scale * objects.host["extent"].max() + 1e-3)
    sdf = wp.zeros(points.shape, dtype=float, device=objects.device)
    depth = wp.zeros(points.shape, dtype=float, device=objects.device)
    wp.launch(sdf_kernels.exact_sdf_points_kernel, dim=points.shape,
              inputs=[objects.mesh_id, max_dist, grasp_object, points], outputs=[sdf, depth], device=objects.device)
    return sdf, depth


def grid_object_sdf(objects: ObjectModel, grasp_object: wp.array, points: wp.array, *,
                    out: wp.array | None = None) -> wp.array:
    """Grid SDF [m] (trilinear, differentiable) of world points ``[B, P]``; writes into ``out`` when given."""
    _check_object_index(objects, grasp_object)
    _check_array("points", points, wp.vec3, (grasp_object.shape[0], points.shape[1]), objects.device)
    if out is None:
        out = wp.zeros(points.shape, dtype=float, device=objects.device, requires_grad=points.requires_grad)
    wp.launch(sdf_kernels.grid_sdf_points_kernel, dim=points.shape,
              inputs=[objects.sdf_values, objects.sdf_origin, objects.sdf_cell, objects.sdf_res, grasp_object, points],
              outputs=[out], device=objects.device)
    return out


def primitive_sdf(hand: HandGeometry, link_X_world: wp.array, points: wp.array) -> np.ndarray:
    """SDF [m] of every hand primitive at world points ``[B, N]``, host ``[B, N, C]`` (inspection / tests)."""
    B, N = points.shape
    _check_array("link_X_world", link_X_world, wp.transform, (B, hand.link_count), hand.device)
    out = wp.zeros((B, N, hand.prim_count), dtype=float, device=hand.device)
    wp.launch(prim_kernels.prim_sdf_points_kernel, dim=(B, N, hand.prim_count),
              inputs=[hand.prim_link, hand.prim_type, hand.prim_X_link, hand.prim_size, link_X_world, points],
              outputs=[out], device=hand.device)
    return out.numpy()


def evaluate_terms(objects: ObjectModel, hand: HandGeometry, batch: HandBatch, *,
                   weights: LossWeights | None = None) -> dict[str, np.ndarray]:
    """One-shot evaluation: unweighted per-grasp values of every term and the metrics (host arrays)."""
    energy = GraspEnergy(objects, hand, batch.grasp_count, weights=weights)
    return energy.metrics(batch)
