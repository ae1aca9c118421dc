"""``dataset export --format dexgraspbench``: grasp files and object folders exactly as DexGraspBench's ``task=eval``
reads them (github.com/JYChen18/DexGraspBench; docs/dataset.md, "Exports").

Layout under ``OUT``::

    graspdata/<object>/scale<KKK>_pose000/<row>.npy   one grasp per file (np.save of a dict; KKK = our scale index)
    objects/<object>/urdf/meshes/convex_piece_<i>.obj CoACD convex pieces of the stored mesh (metres, canonical)
    objects/<object>/info/simplified.json             {"mass": Σ piece volumes, "density": 1, "scale": 1}
    objects/<object>/mesh/simplified.obj              the stored mesh (DexGraspBench's vis tasks)
    objects/<object>/adfg_object.npz                  mesh, face labels, /objects row (for `dataset import`)
    objects.json, export.json                         catalogue (relative paths) and summary

A grasp file holds ``obj_path`` (the object folder, absolute: DexGraspBench opens it from its own checkout),
``obj_scale`` (our ``scale_factor``), ``obj_pose`` (identity, ``[x y z qw qx qy qz]``), ``pregrasp_qpos``,
``grasp_qpos``, ``squeeze_qpos`` (``[x y z qw qx qy qz, joints…]`` float64: the pose of the tool hand's root frame,
its joints in its order and signs, from the hand's ``interop.dexgraspbench``), and our results as ``adfg_row``,
``adfg_object``, ``adfg_scale_index``, ``adfg_d_g`` … ``adfg_valid_func_success``, ``adfg_joint_names`` (the tool's),
``adfg_pregrasp_back_off`` and ``adfg_pregrasp_penetration`` [m], ``adfg_obj_dir`` (the object folder relative to
the file's folder). DexGraspBench writes its evaluation of a file under the same relative path (and copies only
its own keys), so the file name, our row, links the two.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from adfg_warp.errors import DatasetError
from adfg_warp.hands.layout import rot6d_to_matrix, rotation6d, translation
from adfg_warp.hands.model import HandModel
from adfg_warp.interop.frames import (
    OBJECT_FILE,
    Selection,
    conversion,
    mesh_digest,
    to_tool,
    write_object_record,
)
from adfg_warp.rotations import matrix_to_quat
from adfg_warp.synthesis.batch import all_joint_angles
from adfg_warp.synthesis.poses import PREGRASP_TOLERANCE, grasp_poses, six_axis_config
from adfg_warp.validation.squeeze import squeeze_object

FORMAT = "dexgraspbench"
COACD_OPTIONS = {"threshold": 0.05, "max_ch_vertex": 256, "seed": 0}
"""CoACD settings of the convex pieces (DexGraspBench's object preparation uses the same threshold)."""
POSE_KEYS = ("pregrasp_qpos", "grasp_qpos", "squeeze_qpos")


def _convex_pieces(vertices: np.ndarray, faces: np.ndarray) -> list:
    try:
        import coacd
    except ImportError:
        raise DatasetError("--format dexgraspbench needs CoACD for the objects' convex pieces: "
                           "pip install coacd (or pip install 'adfg-warp[interop]')") from None
    import trimesh

    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(np.asarray(vertices, np.float64), np.asarray(faces, np.int64)),
                            decimate=True, **COACD_OPTIONS)
    return [trimesh.Trimesh(v, f, process=True) for v, f in parts]


def write_object_folder(folder: Path, vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray, objects: dict,
                        index: int) -> bool:
    """Write one object folder (above); returns False when it is already there for this mesh (CoACD takes 10–70 s
    an object, so a repeated export reuses it)."""
    import trimesh

    digest = mesh_digest(vertices, faces)
    stamp = folder / "info" / "adfg.json"
    if stamp.is_file() and json.loads(stamp.read_text()).get("digest") == digest:
        return False
    pieces_dir = folder / "urdf" / "meshes"
    for sub in (pieces_dir, folder / "info", folder / "mesh"):
        sub.mkdir(parents=True, exist_ok=True)
    for old in pieces_dir.iterdir():  # every file here is loaded as a piece
        old.unlink()
    pieces = _convex_pieces(vertices, faces)
    for i, piece in enumerate(pieces):
        piece.export(pieces_dir / f"convex_piece_{i:03d}.obj")
    volume = float(sum(abs(p.volume) for p in pieces))
    (folder / "info" / "simplified.json").write_text(json.dumps({"mass": volume, "density": 1.0, "scale": 1.0}))
    trimesh.Trimesh(np.asarray(vertices), np.asarray(faces), process=False).export(folder / "mesh" / "simplified.obj")
    write_object_record(folder / OBJECT_FILE, objects, index, vertices, faces, labels)
    stamp.write_text(json.dumps({"digest": digest, "pieces": len(pieces), "coacd": COACD_OPTIONS}))
    return True


def qpos(position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """``[x y z qw qx qy qz, joints…]`` rows, float64."""
    quat = matrix_to_quat(np.asarray(rotation, np.float64))[:, [3, 0, 1, 2]]
    return np.concatenate([position, quat, joints], axis=1).astype(np.float64)


def export(path: str | Path, out: str | Path, *, accepted_only: bool = True, progress: bool = True,
           hand: str | Path | None = None, config: str | Path | None = None,
           overrides: list[str] | None = None) -> dict:
    """Write the dataset's grasps (accepted ones unless ``accepted_only`` is False) for DexGraspBench; returns a
    summary (files written, grasps, objects made / reused). ``squeeze_qpos`` is the six-axis test's closing target
    under the validation config (defaults, then ``config``, then ``overrides``, e.g. ``six_axis.squeeze=uniform``)."""
    from tqdm import tqdm

    sel = Selection.read(path, accepted_only=accepted_only, hand=hand)
    conv = conversion(sel.spec, FORMAT)
    out = Path(out)
    g, rows, objects = sel.grasps, sel.rows, sel.objects
    meshes, made = {}, 0
    for o in tqdm(sorted({int(o) for o in g["object_index"][rows]}), desc="objects (CoACD)", disable=not progress):
        vertices, faces, labels = sel.store.object_mesh(o)
        meshes[o] = (vertices, faces)
        made += write_object_folder(out / "objects" / str(objects["name"][o]), vertices, faces, labels, objects, o)
    samples = {}
    for r in rows:
        key = (int(g["object_index"][r]), float(g["scale_factor"][r]))
        if key not in samples:
            samples[key] = squeeze_object(*meshes[key[0]], key[1])  # the points of object_samples, + normals
    per_grasp = [samples[(int(g["object_index"][r]), float(g["scale_factor"][r]))] for r in rows]
    poses = grasp_poses(sel.spec, g["q"][rows], [s.points for s in per_grasp], objects=per_grasp,
                        cfg=(cfg := six_axis_config(config, overrides)))
    hand = HandModel.from_spec(sel.spec, "cpu", point_count=1)
    tool_qpos = {}
    for key, q in zip(POSE_KEYS, (poses.pregrasp, poses.grasp, poses.squeeze)):
        pos, rot, joints = to_tool(conv, sel.joint_names, translation(q), rot6d_to_matrix(rotation6d(q)),
                                   all_joint_angles(hand, q))
        tool_qpos[key] = qpos(pos, rot, joints)
    tool_names = [name for name, _ in conv.joints]
    written = []
    for i, r in enumerate(tqdm(rows, desc="grasp files", disable=not progress)):
        name = str(objects["name"][g["object_index"][r]])
        target = out / "graspdata" / name / f"scale{int(g['scale_index'][r]):03d}_pose000" / f"{int(r)}.npy"
        target.parent.mkdir(parents=True, exist_ok=True)
        folder = (out / "objects" / name).resolve()
        record = {"obj_path": str(folder), "obj_scale": float(g["scale_factor"][r]),
                  "obj_pose": np.array([0, 0, 0, 1, 0, 0, 0], np.float64),
                  **{k: tool_qpos[k][i] for k in POSE_KEYS},
                  "adfg_row": int(r), "adfg_object": name, "adfg_scale_index": int(g["scale_index"][r]),
                  "adfg_joint_names": tool_names,
                  "adfg_obj_dir": os.path.relpath(folder, target.parent.resolve()),
                  "adfg_pregrasp_back_off": float(poses.back_off[i]),
                  "adfg_pregrasp_penetration": float(poses.penetration[i]),
                  **{f"adfg_{k}": v for k, v in sel.results(int(r)).items()}}
        np.save(target, record, allow_pickle=True)
        written.append(target)
    catalogue = {str(objects["name"][o]): {"folder": f"objects/{objects['name'][o]}",
                                           "category": str(objects["category"][o]),
                                           "source": str(objects["source"][o]),
                                           "raw_to_canonical": objects["raw_to_canonical"][o].tolist()}
                 for o in meshes}
    (out / "objects.json").write_text(json.dumps(catalogue, indent=2))
    summary = {"format": FORMAT, "out": str(out), "files": len(written), "grasps": len(rows),
               "grasp_dir": "graspdata", "tool_hand": conv.hand, "squeeze": cfg.squeeze, "objects_made": int(made),
               "objects_reused": len(meshes) - int(made),
               "pregrasp_not_free": int(np.count_nonzero(poses.penetration > PREGRASP_TOLERANCE))}
    (out / "export.json").write_text(json.dumps(summary, indent=2))
    return summary
