"""A small dataset for the grasp-stage and viewer tests: the Shadow hand, two procedural objects, six grasps."""

from __future__ import annotations

import json

import numpy as np

from adfg_warp.dataset.store import GraspStore
from adfg_warp.hands.layout import make_q, random_rotations
from adfg_warp.hands.spec import load_hand_spec, spec_from_dict, spec_to_dict
from adfg_warp.objects.generators import generate


def make_dataset(path, *, count: int = 6, spec_edit=None):
    """Write a dataset of ``count`` random Shadow grasps on a drill and a spray bottle; half accepted, rows 0 and 3
    validated (row 0 held). ``spec_edit(dict)`` may change the stored hand spec (a custom hand). Returns the path."""
    spec = load_hand_spec("shadow")
    if spec_edit is not None:
        d = spec_to_dict(spec)
        spec_edit(d)
        spec = spec_from_dict(d)
    rng = np.random.default_rng(3)
    joint_names = [j.name for j in spec.joints if j.movable]
    store = GraspStore.create(path, hand=spec.name, hand_spec=json.dumps(spec_to_dict(spec)), joint_names=joint_names,
                              dof_names=list(spec.dof_names), functional_fingers=["ff"], loss_terms=["a"],
                              scale_count=2, config={}, plan_hash="test")
    dof = len(spec.dof_names)
    objects = []
    for category, seed in (("drill", 1), ("spray_bottle", 2)):
        asset = generate(category, seed)
        labels = asset.face_labels if asset.face_labels is not None else np.arange(len(asset.faces)) % 3
        objects.append({"name": asset.name, "category": category, "source": "procedural", "seed": seed,
                        "extent": 0.2, "scale_sizes": np.array([0.15, 0.2]), "vertices": asset.vertices,
                        "faces": asset.faces, "face_labels": labels})
    q = make_q(rng.uniform(-0.1, 0.1, (count, 3)), random_rotations(count, seed=4), rng.uniform(0, 0.6, (count, dof)))
    grasps = {"q": q, "object_name": [objects[i % 2]["name"] for i in range(count)],
              "scale_index": np.arange(count) % 2, "scale_factor": np.where(np.arange(count) % 2, 1.2, 0.8),
              "unit_id": np.zeros(count), "accepted": np.arange(count) % 2 == 0,
              "validated": np.isin(np.arange(count), [0, 3]), "valid_success": np.arange(count) == 0,
              "valid_func_success": np.zeros(count, bool),
              "joint_angles": rng.uniform(0, 0.6, (count, len(joint_names)))}
    for k, name in enumerate(("d_g", "d_f", "d_ip", "d_sp")):
        grasps[name] = rng.uniform(0, 0.01, count) + 0.001 * k
    store.commit_unit(0, grasps, objects)
    store.mark_complete()
    store.close()
    return path
