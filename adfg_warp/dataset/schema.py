"""The dataset schema: the ``/grasps`` and ``/objects`` fields, their dtypes, shapes, fill values and docs."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

REJECT_REASONS = ("d_g", "d_f", "d_ip", "d_sp", "non_finite")
"""Names of the filter bits, bit i = 1 << i."""


@dataclass(frozen=True)
class Field:
    """One per-row dataset: dtype, trailing shape (may name a dimension), fill value, docstring."""

    dtype: str
    tail: tuple = ()
    fill: Any = 0
    doc: str = ""


def grasp_fields(dof_count: int, joint_count: int) -> dict[str, Field]:
    """The ``/grasps`` schema for a hand with ``dof_count`` parameters and ``joint_count`` named joints."""
    return {
        "q": Field("f4", (9 + dof_count,), 0.0,
                   "grasp parameters [translation m, 6-D rotation, dof rad] (conventions)"),
        "wrist_translation": Field("f4", (3,), 0.0, "wrist position in the object's canonical frame [m]"),
        "wrist_quat": Field("f4", (4,), 0.0, "wrist orientation, quaternion (x, y, z, w)"),
        "joint_angles": Field("f4", (joint_count,), 0.0, "all named movable joints [rad], order = attr joint_names"),
        "object_index": Field("i4", (), -1, "row in /objects"),
        "scale_index": Field("i2", (), -1, "index of the object scale (0..scale_count-1)"),
        "object_scale": Field("f4", (), 0.0, "OBB max extent of the object at this scale [m]"),
        "scale_factor": Field("f4", (), 0.0, "factor applied to the stored /objects mesh for this scale"),
        "unit_id": Field("i4", (), -1, "work unit that produced the grasp (resume bookkeeping)"),
        "init_option": Field("i2", (), -1, "initialization variant (functional finger / thumb GF option index)"),
        "functional_finger": Field("i2", (), -1, "index into attr functional_fingers of the finger used for d_f"),
        "d_g": Field("f4", (), np.nan, "grasp-part distance [m]: mean over A_H_G of nearest A_O_G point distance"),
        "d_f": Field("f4", (), np.nan, "functional distance [m]: mean over A_H_F of nearest A_O_F distance"),
        "d_ip": Field("f4", (), np.nan, "max depth of the hand's collision-primitive surfaces inside the object [m] "
                      "(exact mesh SDF, branch and bound: at most 0.1 mm below the truth)"),
        "d_ip_surface": Field("f4", (), np.nan, "max depth of the hand surface samples inside the object [m] (exact "
                              "mesh query; misses edges and corners between samples, for comparison)"),
        "d_sp": Field("f4", (), np.nan, "max depth between different hand parts [m]"),
        "loss": Field("f4", (), np.nan, "final total loss"),
        "loss_terms": Field("f4", ("term_count",), np.nan, "final weighted loss terms, order = attr loss_terms"),
        "steps": Field("i4", (), 0, "optimization steps taken"),
        "accepted": Field("?", (), False, "passed every synthesis filter"),
        "reject_mask": Field("u1", (), 0, "bit i set = failed filter REJECT_REASONS[i]"),
        "validated": Field("?", (), False, "the six-axis test has run on this grasp"),
        "valid_success": Field("?", (), False, "held through all six force phases, and the settle phase moved the "
                               "object less than six_axis.max_settle_displacement / max_settle_rotation_deg"),
        "valid_func_success": Field("?", (), False, "held and the functional finger pressed the functional part"),
        "valid_displacement": Field("f4", (6,), np.nan, "object displacement at the end of each phase [m]"),
        "valid_rotation": Field("f4", (6,), np.nan, "object rotation at the end of each phase [rad]"),
        "valid_func_force": Field("f4", (), np.nan, "functional finger contact force on the functional part [N]"),
        "valid_success_unbounded": Field("?", (), False, "held through all six force phases, whatever the settle "
                                         "motion (valid_success also bounds it)"),
        "valid_failed_phase": Field("i1", (), -1, "first failed force phase (0..5 = +x, -x, +y, -y, +z, -z), -1 "
                                    "when held through all six (or not validated)"),
        "valid_settle_displacement": Field("f4", (), np.nan, "object COM motion during the settle phase (closing "
                                           "and squeeze, no force), from the grasp pose [m]"),
        "valid_settle_rotation": Field("f4", (), np.nan, "object rotation during the settle phase, from the grasp "
                                       "pose [rad]"),
    }


OBJECT_FIELDS = {
    "name": Field("S64", (), b"", "object id"),
    "category": Field("S32", (), b"", "category"),
    "source": Field("S256", (), b"", "'procedural' or the ingested file path"),
    "seed": Field("i8", (), -1, "generator seed (-1 for ingested meshes)"),
    "file_hash": Field("S64", (), b"", "sha256 of the ingested file ('' for procedural)"),
    "extent": Field("f4", (), 0.0, "OBB max extent of the stored mesh [m]"),
    "scale_sizes": Field("f4", ("scale_count",), 0.0, "OBB max extent at each scale [m]"),
    "vertex_start": Field("i8", (), 0, "first row of /objects/vertices"),
    "vertex_count": Field("i8", (), 0, "vertex count"),
    "face_start": Field("i8", (), 0, "first row of /objects/faces"),
    "face_count": Field("i8", (), 0, "face count"),
    "raw_to_canonical": Field("f8", (4, 4), np.eye(4), "4x4 transform taking the ingested (raw) mesh's coordinates "
                              "to the stored canonical frame [m]; identity for procedural objects"),
}
"""The ``/objects`` schema; meshes live in ``/objects/vertices`` [V, 3] f4, ``faces`` [F, 3] i4 (object-local
indices), ``face_labels`` [F] i1 (PartLabel)."""

MESH_FIELDS = {"vertices": ("f4", 3), "faces": ("i4", 3), "face_labels": ("i1", None)}
"""``/objects`` mesh arrays (CSR over objects): dtype and row width (None: one value per row)."""

FORMAT_NAME = "adfg-warp-grasps"
FORMAT_VERSION = 1
"""Readers refuse newer versions. Additions that old readers ignore (checksums, synthesized counts, raw_to_canonical)
keep the version; a file without them reads, and ``dataset verify`` says it has no checksums."""


def schema_dims(attrs: dict) -> dict[str, int]:
    """The named dimensions of a dataset from its root attributes (JSON text or decoded)."""
    def _list(key):
        v = attrs[key]
        return json.loads(v) if isinstance(v, str) else list(v)
    return {"term_count": len(_list("loss_terms")), "scale_count": int(attrs["scale_count"]),
            "dof_count": len(_list("dof_names")), "joint_count": len(_list("joint_names"))}


def tail_shape(field: Field, dims: dict[str, int]) -> tuple:
    """The trailing shape of ``field`` with named dimensions resolved."""
    return tuple(dims[d] if isinstance(d, str) else d for d in field.tail)


def schema_of(attrs: dict) -> tuple[dict[str, Field], dict[str, int]]:
    """The ``/grasps`` fields and the dimensions of a dataset with these root attributes."""
    dims = schema_dims(attrs)
    return grasp_fields(dims["dof_count"], dims["joint_count"]), dims
