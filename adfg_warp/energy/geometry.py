"""Static hand arrays the loss kernels read (:class:`HandGeometry`) and the world-space hand data of a batch of
grasps that FK writes for them (:class:`HandBatch`). Shapes and units as in docs/conventions.md."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import warp as wp

from adfg_warp.errors import KernelInputError
from adfg_warp.kernels.enums import PrimType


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
    contact_link: wp.array | None = None
    """Link of each contact candidate, shape [K], int32 (the opposition patches); ``None`` when not given."""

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
        contact_link: np.ndarray | None = None,
    ) -> HandGeometry:
        """Build from host arrays (shapes as in docs/conventions.md; ``prim_X_link`` as [C, 7] p + quat xyzw).
        ``contact_link`` (optional, [K]): the link of each contact candidate (the opposition-contact patches)."""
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
        if not np.isin(prim_type, [int(t) for t in PrimType]).all():
            names = ", ".join(f"{t.name}={int(t)}" for t in PrimType)
            raise KernelInputError(f"HandGeometry: prim_type values must be PrimType codes ({names})")
        if len(prim_pair) and (prim_pair.min() < 0 or prim_pair.max() >= count):
            raise KernelInputError(f"HandGeometry: prim_pair indices must be in [0, {count - 1}]")
        if len(surface_link) and (surface_link.min() < 0 or surface_link.max() >= link_count):
            raise KernelInputError(f"HandGeometry: surface_link values must be in [0, {link_count - 1}]")
        if len(offsets) < 2 or offsets[0] != 0 or np.any(np.diff(offsets) < 0):
            raise KernelInputError("HandGeometry: anchor_func_offsets must be CSR offsets [0, …, Af] with F ≥ 1 "
                                   "fingers")
        if contact_link is not None:
            contact_link = np.asarray(contact_link, dtype=np.int32).reshape(-1)
            if len(contact_link) != contact_count:
                raise KernelInputError(f"HandGeometry: contact_link has {len(contact_link)} entries but "
                                       f"contact_count is {contact_count}")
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
            contact_link=arr(contact_link, wp.int32) if contact_link is not None and len(contact_link) else None,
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
            contact_link=host("contact_link"),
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
    patch_link: wp.array | None = None
    """Opposition contact: the link whose contact candidates each grasp pulls onto the object, shape [B], int32."""
    patch_weight: wp.array | None = None
    """Opposition contact: its weight per grasp [1/m] (0: off), shape [B]; ``None``: the term is off."""

    @property
    def grasp_count(self) -> int:
        return self.grasp_object.shape[0]
