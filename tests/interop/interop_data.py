"""Small consistent datasets for the interop tests: a packaged hand, two box objects (CoACD splits a box in well
under a second), grasps whose wrist pose and joint angles agree with ``q``."""

from __future__ import annotations

import json

import numpy as np
import trimesh

from adfg_warp.dataset.store import GraspStore
from adfg_warp.hands.layout import make_q, random_rotations
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import load_hand_spec, spec_to_dict
from adfg_warp.rotations import matrix_to_quat
from adfg_warp.synthesis.batch import all_joint_angles


def box_object(name: str, extents, category: str) -> dict:
    mesh = trimesh.creation.box(extents=extents)
    labels = np.zeros(len(mesh.faces), np.int8)
    labels[:4] = 1
    labels[4:8] = 2
    return {"name": name, "category": category, "source": "procedural", "seed": 1, "extent": float(max(extents)),
            "scale_sizes": float(max(extents)) * np.array([0.8, 1.2]), "vertices": np.asarray(mesh.vertices),
            "faces": np.asarray(mesh.faces), "face_labels": labels, "raw_to_canonical": np.diag([2.0, 2.0, 2.0, 1.0])}


def make_dataset(path, hand: str, *, count: int = 6, seed: int = 3):
    """``count`` grasps of ``hand`` at random poses 8–12 cm from two boxes (even rows on the first), rows 0–3
    accepted, row 0 validated and held; joints uniform within the limits. Returns ``(path, q, joint_angles)``."""
    spec = load_hand_spec(hand)
    model = HandModel.from_spec(spec, "cpu", point_count=1)
    rng = np.random.default_rng(seed)
    lower, upper = model.joint_lower.numpy(), model.joint_upper.numpy()
    direction = rng.normal(size=(count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    rot = random_rotations(count, seed=seed)
    q = make_q(direction * rng.uniform(0.08, 0.12, (count, 1)), rot, rng.uniform(lower, upper, (count, len(lower))))
    angles = all_joint_angles(model, q)
    objects = [box_object("box_a", (0.05, 0.03, 0.12), "drill"), box_object("box_b", (0.04, 0.04, 0.08), "stapler")]
    joint_names = [j.name for j in spec.joints if j.movable]
    store = GraspStore.create(path, hand=spec.name, hand_spec=json.dumps(spec_to_dict(spec)), joint_names=joint_names,
                              dof_names=list(spec.dof_names), functional_fingers=[f.name for f in spec.functional],
                              loss_terms=["a"], scale_count=2, config={}, plan_hash="interop-test")
    i = np.arange(count)
    grasps = {"q": q, "wrist_translation": q[:, :3], "wrist_quat": matrix_to_quat(rot.astype(np.float64)),
              "joint_angles": angles, "object_name": [objects[k % 2]["name"] for k in i], "scale_index": i % 2,
              "scale_factor": np.where(i % 2, 1.2, 0.8), "unit_id": np.zeros(count), "accepted": i < 4,
              "validated": i == 0, "valid_success": i == 0, "valid_func_success": np.zeros(count, bool),
              "d_g": rng.uniform(0, 0.01, count), "d_f": rng.uniform(0, 0.01, count), "d_ip": np.full(count, 0.001),
              "d_sp": np.zeros(count)}
    store.commit_unit(0, grasps, objects)
    store.mark_complete()
    store.close()
    return path, q, angles
