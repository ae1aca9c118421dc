"""The numpy-level object record every stage exchanges: a labelled triangle mesh in its canonical frame."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np


class PartLabel(enum.IntEnum):
    """Part label of a face or a surface point."""

    OTHER = 0
    """Neither grasped nor functional (e.g. a drill's chuck)."""
    GRASP = 1
    """The grasping part A_O_G (handle, body)."""
    FUNCTIONAL = 2
    """The functional part A_O_F (trigger, button, pump head, stapler top, spray trigger)."""


@dataclass(frozen=True)
class ObjectAsset:
    """A labelled object mesh in its canonical frame, in metres.

    The canonical frame is centred on the bounding-box centre with axes along the oriented bounding box (see
    ``adfg_warp.objects.ingest``). Scaling an asset (``scaled``) multiplies vertices; labels are unchanged.
    """

    name: str
    """Unique object id, e.g. ``"drill_000042"``."""
    category: str
    """Category name (``drill``, ``flashlight``, ``stapler``, ``spray_bottle``, ``lotion_bottle``)."""
    vertices: np.ndarray
    """Vertex positions [m], shape [vertex_count, 3], float64."""
    faces: np.ndarray
    """Triangle vertex indices, shape [face_count, 3], int64, counter-clockwise seen from outside."""
    face_labels: np.ndarray | None
    """:class:`PartLabel` per face, shape [face_count], int8; ``None`` until the affordance stage labels it."""
    source: str = "procedural"
    """``"procedural"`` or the path of the ingested file."""
    seed: int | None = None
    """Generator seed for procedural objects."""
    meta: dict = field(default_factory=dict)
    """Free-form provenance (generator parameters, file hash, unit conversion)."""

    @property
    def extent(self) -> float:
        """Largest side [m] of the axis-aligned box of the canonical frame (= the OBB's largest extent)."""
        return float(np.max(self.vertices.max(axis=0) - self.vertices.min(axis=0)))

    def scaled(self, size: float) -> ObjectAsset:
        """A copy scaled uniformly about the origin so that :attr:`extent` equals ``size`` [m]."""
        factor = size / self.extent
        return ObjectAsset(
            name=self.name,
            category=self.category,
            vertices=self.vertices * factor,
            faces=self.faces,
            face_labels=self.face_labels,
            source=self.source,
            seed=self.seed,
            meta={**self.meta, "scale_factor": factor},
        )
