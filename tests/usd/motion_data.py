"""A three-grasp Allegro dataset on a small box for the recording tests: quick to simulate on the CPU.

Row 0 already carries (made-up) validation results, rows 1 and 2 none. Rows: the fingers wrapped round the box,
the hand open beside it, and the fingers half closed.
"""

from __future__ import annotations

import numpy as np
import trimesh

from adfg_warp.dataset.store import GraspStore
from adfg_warp.hands.layout import make_q
from adfg_warp.hands.spec import load_hand_spec, resolve_hand_path
from adfg_warp.objects.asset import PartLabel

STORED_RESULTS = ["validated", "valid_success", "valid_func_success", "valid_displacement", "valid_rotation",
                  "valid_func_force"]
"""The fields a validation writes; row 0's made-up values must survive a recording."""
SHORT = ["--set", "six_axis.settle_time=0.04", "--set", "six_axis.phase_time=0.01", "--set", "record.fps=100"]
"""A very short six-axis test (20 + 6 × 5 steps of 2 ms), recorded every 5 steps."""


def make_box_dataset(path):
    """Write the dataset to ``path``; returns ``path``."""
    spec = load_hand_spec("allegro")
    mesh = trimesh.creation.box(extents=(0.05, 0.1, 0.05)).subdivide()
    far = mesh.triangles_center[:, 0] > 0.024  # the face the fingertips press: functional
    labels = np.where(far, PartLabel.FUNCTIONAL, PartLabel.GRASP).astype(np.int8)
    wrapped = [0.0, 0.5, 0.5, 0.5] * 3 + [1.2, 0.3, 0.3, 0.3]
    opened = [0.0, -0.19, -0.17, -0.2] * 3 + [0.27, -0.1, -0.18, -0.16]
    half = list(0.5 * (np.array(wrapped) + np.array(opened)))
    centre = np.array([0.045, 0.0, 0.04])  # the box centre in the palm frame
    q = make_q(np.repeat(-centre[None], 3, 0), np.repeat(np.eye(3)[None], 3, 0), np.array([wrapped, opened, half]))
    store = GraspStore.create(path, hand="allegro", hand_spec=resolve_hand_path("allegro").read_text(),
                              joint_names=spec.dof_names, dof_names=spec.dof_names,
                              functional_fingers=[f.name for f in spec.functional], loss_terms=["total"],
                              scale_count=1, config={}, plan_hash="test")
    obj = {"name": "box", "category": "test", "vertices": np.asarray(mesh.vertices), "faces": np.asarray(mesh.faces),
           "face_labels": labels, "extent": 0.1, "scale_sizes": [0.1]}
    grasps = {"object_name": np.array(["box"] * 3, dtype=object), "q": q, "scale_factor": np.ones(3, np.float32),
              "accepted": np.array([True, True, False]), "functional_finger": np.zeros(3, np.int16),
              "validated": np.array([True, False, False]), "valid_success": np.array([True, False, False]),
              "valid_displacement": np.full((3, 6), 0.125, np.float32)}
    store.commit_unit(0, grasps, [obj])
    store.mark_complete()
    store.close()
    return path
