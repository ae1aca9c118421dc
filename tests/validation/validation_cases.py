"""Hand-made Allegro grasps of a box shared by the validation tests (imported as ``validation_cases``; pytest puts
this folder on sys.path, as for ``tests/kernels/kernel_cases.py``)."""

from __future__ import annotations

import numpy as np
import trimesh

from adfg_warp.dataset.store import GraspStore
from adfg_warp.hands import layout
from adfg_warp.hands.spec import load_hand_spec, resolve_hand_path
from adfg_warp.objects.asset import ObjectAsset, PartLabel

BOX_CENTER = np.array([0.045, 0.0, 0.04])  # in the palm frame: in front of the palm (+x), level with the fingers


def box(func_side: str) -> ObjectAsset:
    """5 × 10 × 5 cm box, subdivided so that part labels are local; the functional part is either the far face
    (+x, where the fingertips press) or the near face (−x, against the palm: no finger touches it)."""
    mesh = trimesh.creation.box(extents=(0.05, 0.1, 0.05)).subdivide().subdivide()
    c = mesh.triangles_center
    func = c[:, 0] > 0.024 if func_side == "far" else c[:, 0] < -0.024
    labels = np.where(func, PartLabel.FUNCTIONAL, PartLabel.GRASP).astype(np.int8)
    return ObjectAsset(f"box_{func_side}", "test", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)


def grasp(joints) -> np.ndarray:
    """Wrist pose in the box frame (palm axes = box axes), hand joints as given."""
    return layout.make_q(-BOX_CENTER[None], np.eye(3)[None], np.asarray(joints, np.float64)[None])[0]


ENCLOSE = grasp([0, 0.5, 0.5, 0.5] * 3 + [1.2, 0.3, 0.3, 0.3])
OPEN = grasp([0, -0.19, -0.17, -0.2] * 3 + [0.27, -0.1, -0.18, -0.16])
# Only the index finger touches (from the far side); the other fingers bend backwards, the thumb stays out.
PINCH = grasp([0, 0.5, 0.5, 0.5] + [0, -0.19, -0.17, -0.2] * 2 + [0.27, -0.1, -0.18, -0.16])


def allegro_store(path, scale_count: int = 1) -> tuple[GraspStore, dict]:
    """A new Allegro grasp store at ``path`` and the ``box("far")`` object record for its ``commit_unit``."""
    spec = load_hand_spec("allegro")
    far = box("far")
    store = GraspStore.create(path, hand="allegro", hand_spec=resolve_hand_path("allegro").read_text(),
                              joint_names=spec.dof_names, dof_names=spec.dof_names,
                              functional_fingers=[f.name for f in spec.functional], loss_terms=["total"],
                              scale_count=scale_count, config={}, plan_hash="test")
    obj = {"name": far.name, "category": "test", "vertices": far.vertices, "faces": far.faces,
           "face_labels": far.face_labels, "extent": far.extent, "scale_sizes": [far.extent] * scale_count}
    return store, obj
