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


def procedural_name(category: str, seed: int) -> str:
    """Name of the procedural object of ``category`` made with generator seed ``seed``, e.g. ``"drill_0000042"``
    (``assets generate`` and ``synth`` both name objects with it, so one seed's object has one name)."""
    return f"{category}_{int(seed):07d}"


@dataclass(frozen=True)
class ObjectAsset:
    """A labelled object mesh in its canonical frame, in metres.

    The canonical frame is centred on the bounding-box centre with axes along the oriented bounding box (see
    ``adfg_warp.objects.ingest``). Scaling an asset (``scaled``) multiplies vertices; labels are unchanged.
    """

    name: str
    """Unique object id, e.g. ``"drill_0000042"`` (:func:`procedural_name`) or ``"drill_<file stem>"`` (ingested)."""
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

    @property
    def raw_to_canonical(self) -> np.ndarray:
        """4×4 float64 matrix from the source geometry to this asset: ``x_asset = A[:3, :3] @ x_raw + A[:3, 3]``.

        Ingested assets: ``x_raw`` is a point of the mesh file, in the file's units (``meta["raw_to_canonical"]``,
        written by ingestion: rotation into the canonical frame, then the unit factor). Procedural assets are made in
        their canonical frame: the identity (their build frame is ``meta["build_to_canonical"]``). :meth:`scaled`
        composes its scale factor on top, so the matrix always maps the source onto these vertices.
        """
        stored = self.meta.get("raw_to_canonical")
        return np.eye(4) if stored is None else np.asarray(stored, dtype=np.float64).reshape(4, 4)

    def scaled(self, size: float) -> ObjectAsset:
        """A copy scaled uniformly about the origin so that :attr:`extent` equals ``size`` [m]."""
        factor = size / self.extent
        to_scaled = self.raw_to_canonical.copy()
        to_scaled[:3, :] *= factor
        return ObjectAsset(
            name=self.name,
            category=self.category,
            vertices=self.vertices * factor,
            faces=self.faces,
            face_labels=self.face_labels,
            source=self.source,
            seed=self.seed,
            meta={**self.meta, "scale_factor": factor, "raw_to_canonical": to_scaled.tolist()},
        )
