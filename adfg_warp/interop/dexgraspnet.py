"""``dataset export --format dexgraspnet``: DexGraspNet's dataset layout and loader conventions
(github.com/PKU-EPIC/DexGraspNet, ``grasp_generation/tests/visualize_result.py`` and ``utils/object_model.py``).

Layout under ``OUT``::

    <object>.npy                          np.save of a list of dicts, one per grasp (``--result_path OUT``)
    meshdata/<object>/coacd/decomposed.obj the stored mesh in metres (ObjectModel multiplies it by ``scale``)
    meshdata/<object>/adfg_object.npz     mesh, face labels, /objects row (for `dataset import`)
    objects.json, export.json

A grasp: ``{"scale": s, "qpos": {...}, "adfg": {...}}``. ``qpos`` holds ``WRJTx/y/z`` (the root position [m]),
``WRJRx/y/z`` (static x-y-z Euler angles [rad]: ``R = Rz·Ry·Rx``, ``transforms3d.euler.euler2mat``'s default
``sxyz``, i.e. URDF roll-pitch-yaw: ``rotations.matrix_to_rpy``) and every joint under the tool's name
(``robot0:FFJ3`` … for Shadow, ``joint_0.0`` … for Allegro; the hand's ``interop.dexgraspnet``).
The pose is in the object frame with the mesh scaled by ``scale`` (our ``scale_factor``), as DexGraspNet's
ObjectModel scales ``decomposed.obj``. ``adfg`` carries the dataset row, the metrics and the six-axis results.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from adfg_warp.interop.frames import OBJECT_FILE, Selection, conversion, to_tool, write_object_record
from adfg_warp.rotations import matrix_to_rpy, quat_to_matrix

FORMAT = "dexgraspnet"
TRANSLATION_NAMES = ("WRJTx", "WRJTy", "WRJTz")
ROTATION_NAMES = ("WRJRx", "WRJRy", "WRJRz")


def export(path: str | Path, out: str | Path, *, accepted_only: bool = True, hand: str | Path | None = None) -> dict:
    """Write the dataset's grasps (accepted ones unless ``accepted_only`` is False) for DexGraspNet; returns a
    summary."""
    import trimesh

    sel = Selection.read(path, accepted_only=accepted_only, hand=hand)
    conv = conversion(sel.spec, FORMAT)
    g, rows, objects = sel.grasps, sel.rows, sel.objects
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    pos, rot, joints = to_tool(conv, sel.joint_names, g["wrist_translation"][rows],
                               quat_to_matrix(g["wrist_quat"][rows].astype(np.float64)), g["joint_angles"][rows])
    euler = matrix_to_rpy(rot)
    written, catalogue = [], {}
    for o in sorted({int(o) for o in g["object_index"][rows]}):
        name = str(objects["name"][o])
        vertices, faces, labels = sel.store.object_mesh(o)
        folder = out / "meshdata" / name
        (folder / "coacd").mkdir(parents=True, exist_ok=True)
        trimesh.Trimesh(np.asarray(vertices), np.asarray(faces), process=False).export(folder / "coacd" /
                                                                                      "decomposed.obj")
        write_object_record(folder / OBJECT_FILE, objects, o, vertices, faces, labels)
        records = []
        for i in np.flatnonzero(g["object_index"][rows] == o):
            r = int(rows[i])
            qpos = {**dict(zip(TRANSLATION_NAMES, map(float, pos[i]))),
                    **dict(zip(ROTATION_NAMES, map(float, euler[i]))),
                    **{tool: float(v) for (tool, _), v in zip(conv.joints, joints[i])}}
            records.append({"scale": float(g["scale_factor"][r]), "qpos": qpos,
                            "adfg": {"row": r, "scale_index": int(g["scale_index"][r]), **sel.results(r)}})
        target = out / f"{name}.npy"
        np.save(target, np.array(records, dtype=object), allow_pickle=True)
        written.append(target)
        catalogue[name] = {"mesh": f"meshdata/{name}/coacd/decomposed.obj", "category": str(objects["category"][o]),
                           "source": str(objects["source"][o]),
                           "raw_to_canonical": objects["raw_to_canonical"][o].tolist()}
    (out / "objects.json").write_text(json.dumps(catalogue, indent=2))
    summary = {"format": FORMAT, "out": str(out), "files": len(written), "grasps": len(rows), "tool_hand": conv.hand}
    (out / "export.json").write_text(json.dumps(summary, indent=2))
    return summary
