"""``dataset import DIR --format dexgraspbench|dexgraspnet --hand H --out FILE``: grasps written for (or by) another
tool, back into the HDF5 schema so that ``validate``, ``dataset stats`` and the viewers run on them.

Objects come from the ``adfg_object.npz`` our exports write beside each mesh (the exact stored mesh, its part labels
and ``/objects`` row); a folder without one (grasps made elsewhere) gives its mesh (DexGraspBench: ``mesh/
simplified.obj``, else the convex pieces together; DexGraspNet: ``coacd/decomposed.obj``) with no part labels
(category ``unknown``: SR_func is then false), its extent the largest bounding-box side. Every imported grasp is
``accepted``; metrics and six-axis results our exports carry are kept, others are unknown (NaN / not validated).
Pregrasp and squeeze poses are not stored (our validation makes its own squeeze).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from adfg_warp.errors import DatasetError
from adfg_warp.hands.layout import make_q
from adfg_warp.hands.spec import HandSpec, load_hand_spec, spec_to_dict
from adfg_warp.interop import dexgraspnet
from adfg_warp.interop.frames import OBJECT_FILE, RESULT_KEYS, conversion, from_tool
from adfg_warp.rotations import matrix_to_quat, quat_to_matrix, rpy_to_matrix

FORMATS = ("dexgraspbench", "dexgraspnet")


def _load_mesh(files: list[Path]) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    parts = [trimesh.load(f, force="mesh", process=False) for f in files]
    mesh = trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]
    return np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)


class _Objects:
    """The distinct objects of an import, keyed by folder."""

    def __init__(self):
        self.rows: dict[str, dict] = {}
        self.factors: dict[str, set] = {}

    def add(self, folder: Path, mesh_files, factor: float) -> str:
        key = str(folder.resolve())
        if key not in self.rows:
            record = folder / OBJECT_FILE
            if record.is_file():
                with np.load(record) as z:
                    meta = json.loads(str(z["meta"]))
                    row = {**meta, "vertices": z["vertices"], "faces": z["faces"], "face_labels": z["face_labels"],
                           "raw_to_canonical": np.asarray(meta["raw_to_canonical"]),
                           "scale_sizes": np.asarray(meta["scale_sizes"])}
            else:
                files = mesh_files()
                if not files:
                    raise DatasetError(f"{folder}: no mesh found for this object (expected {OBJECT_FILE} or a mesh)")
                v, f = _load_mesh(files)
                row = {"name": folder.name, "category": "unknown", "source": str(folder), "seed": -1, "file_hash": "",
                       "extent": float(np.ptp(v, axis=0).max()), "vertices": v, "faces": f,
                       "face_labels": np.zeros(len(f), np.int8), "raw_to_canonical": np.eye(4), "scale_sizes": None}
            self.rows[key] = row
            self.factors[key] = set()
        self.factors[key].add(float(factor))
        return key

    def finish(self) -> tuple[list[dict], int]:
        """The ``/objects`` rows and the scale count (foreign objects: their distinct scales, extent × factor)."""
        count = max([len(r["scale_sizes"]) for r in self.rows.values() if r["scale_sizes"] is not None]
                    + [len(f) for f in self.factors.values()])
        out = []
        for key, row in self.rows.items():
            sizes = row["scale_sizes"]
            if sizes is None:
                sizes = row["extent"] * np.array(sorted(self.factors[key]))
            row["scale_sizes"] = np.resize(np.asarray(sizes, np.float64), count)
            out.append(row)
        return out, count

    def scale_index(self, key: str, factor: float) -> int:
        return sorted(self.factors[key]).index(float(factor))


def _dexgraspbench(folder: Path, objects: _Objects) -> list[dict]:
    files = sorted(p for p in folder.rglob("*.npy"))
    if not files:
        raise DatasetError(f"{folder}: no *.npy grasp files (DexGraspBench: one dict per file)")
    grasps = []
    for path in files:
        try:
            rec = np.load(path, allow_pickle=True).item()
        except (ValueError, OSError) as exc:
            raise DatasetError(f"{path}: not a DexGraspBench grasp file ({exc})") from None
        if not isinstance(rec, dict) or not {"obj_path", "obj_scale", "grasp_qpos"} <= set(rec):
            raise DatasetError(f"{path}: not a DexGraspBench grasp file (needs obj_path, obj_scale, grasp_qpos)")
        obj = Path(rec["obj_path"])
        if not obj.is_dir() and "adfg_obj_dir" in rec:
            obj = path.parent / rec["adfg_obj_dir"]
        if not obj.is_dir():
            raise DatasetError(f"{path}: obj_path {rec['obj_path']!r} is not a folder")

        def meshes(obj=obj):
            simplified = obj / "mesh" / "simplified.obj"
            return [simplified] if simplified.is_file() else sorted((obj / "urdf" / "meshes").glob("*.obj"))

        key = objects.add(obj, meshes, float(rec["obj_scale"]))
        grasps.append({"object": key, "factor": float(rec["obj_scale"]), "pose": np.asarray(rec["grasp_qpos"], float),
                       "obj_pose": np.asarray(rec.get("obj_pose", [0, 0, 0, 1, 0, 0, 0]), float),
                       "scale_index": rec.get("adfg_scale_index"),
                       "results": {k: rec[f"adfg_{k}"] for k in RESULT_KEYS if f"adfg_{k}" in rec}})
    return grasps


def _tool_pose_dexgraspbench(grasps: list[dict], conv) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hand root pose in the object frame and the tool's joints, [B, 3], [B, 3, 3], [B, K]."""
    pose = np.stack([g["pose"] for g in grasps])
    obj = np.stack([g["obj_pose"] for g in grasps])
    if pose.shape[1] != 7 + len(conv.joints):
        raise DatasetError(f"grasp_qpos has {pose.shape[1]} values; DexGraspBench's {conv.hand} has "
                           f"{7 + len(conv.joints)} (7 + its joints)")
    r_obj = quat_to_matrix(obj[:, [4, 5, 6, 3]])
    r_hand = quat_to_matrix(pose[:, [4, 5, 6, 3]])
    pos = np.einsum("bji,bj->bi", r_obj, pose[:, :3] - obj[:, :3])
    return pos, np.einsum("bji,bjk->bik", r_obj, r_hand), pose[:, 7:]


def _dexgraspnet(folder: Path, objects: _Objects, conv) -> tuple[list[dict], np.ndarray, np.ndarray, np.ndarray]:
    files = sorted(folder.glob("*.npy"))
    if not files:
        raise DatasetError(f"{folder}: no <object>.npy files (DexGraspNet: a list of grasp dicts per object)")
    grasps, pos, euler, joints = [], [], [], []
    for path in files:
        try:
            records = np.load(path, allow_pickle=True)
        except (ValueError, OSError) as exc:
            raise DatasetError(f"{path}: not a DexGraspNet result file ({exc})") from None
        code = path.stem
        mesh_dir = next((d for d in (folder / "meshdata" / code, folder.parent / "meshdata" / code) if d.is_dir()),
                        None)
        if mesh_dir is None:
            raise DatasetError(f"{path}: no meshdata/{code}/ beside it or in its parent folder")
        for i, rec in enumerate(records):
            qpos = rec.get("qpos") if isinstance(rec, dict) else None
            names = [*dexgraspnet.TRANSLATION_NAMES, *dexgraspnet.ROTATION_NAMES, *(t for t, _ in conv.joints)]
            missing = [n for n in names if qpos is None or n not in qpos]
            if missing:
                raise DatasetError(f"{path}[{i}]: qpos lacks {missing[:4]} (hand {conv.hand!r} of DexGraspNet)")
            key = objects.add(mesh_dir, lambda d=mesh_dir: [d / "coacd" / "decomposed.obj"], float(rec["scale"]))
            extra = rec.get("adfg", {})
            grasps.append({"object": key, "factor": float(rec["scale"]), "scale_index": extra.get("scale_index"),
                           "results": {k: extra[k] for k in RESULT_KEYS if k in extra}})
            pos.append([qpos[n] for n in dexgraspnet.TRANSLATION_NAMES])
            euler.append([qpos[n] for n in dexgraspnet.ROTATION_NAMES])
            joints.append([qpos[t] for t, _ in conv.joints])
    return grasps, np.asarray(pos, float), rpy_to_matrix(np.asarray(euler, float)), \
        np.asarray(joints, float)


def _finger(spec: HandSpec, category: str) -> int:
    from adfg_warp.objects.categories import CATEGORIES, load_category

    if category not in CATEGORIES:
        return -1
    names = [f.name for f in spec.functional]
    finger = load_category(category).functional_finger
    return names.index(finger) if finger in names else -1


def import_dataset(folder: str | Path, fmt: str, hand: str, out: str | Path, *, overwrite: bool = False) -> dict:
    """Read ``folder`` (a DexGraspBench grasp folder, searched recursively, or a DexGraspNet result folder) of grasps
    of hand ``hand`` and write them as a complete dataset ``out``; returns a summary."""
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.synthesis.batch import LOSS_TERMS

    if fmt not in FORMATS:
        raise DatasetError(f"--format {fmt!r}: choose one of {', '.join(FORMATS)}")
    folder = Path(folder)
    if not folder.is_dir():
        raise DatasetError(f"{folder}: no such folder")
    spec = load_hand_spec(hand)
    conv = conversion(spec, fmt)
    objects = _Objects()
    if fmt == "dexgraspbench":
        grasps = _dexgraspbench(folder, objects)
        pos, rot, tool = _tool_pose_dexgraspbench(grasps, conv)
    else:
        grasps, pos, rot, tool = _dexgraspnet(folder, objects, conv)
    joint_names = [j.name for j in spec.joints if j.movable]
    wrist, wrist_rot, angles = from_tool(conv, joint_names, pos, rot, tool)
    dof = angles[:, [joint_names.index(n) for n in spec.dof_names]]
    rows, scale_count = objects.finish()
    by_key = {key: row for key, row in objects.rows.items()}
    names = np.array([str(by_key[g["object"]]["name"]) for g in grasps])
    scale_index = np.array([g["scale_index"] if g["scale_index"] is not None else
                            objects.scale_index(g["object"], g["factor"]) for g in grasps], np.int16)
    factor = np.array([g["factor"] for g in grasps])
    extent = np.array([float(by_key[g["object"]]["extent"]) for g in grasps])
    records = {"q": make_q(wrist, wrist_rot, dof), "wrist_translation": wrist.astype(np.float32),
               "wrist_quat": matrix_to_quat(wrist_rot).astype(np.float32), "joint_angles": angles.astype(np.float32),
               "object_name": names, "scale_index": scale_index, "scale_factor": factor.astype(np.float32),
               "object_scale": (extent * factor).astype(np.float32), "accepted": np.ones(len(grasps), bool),
               "unit_id": np.zeros(len(grasps), np.int32),
               "functional_finger": np.array([_finger(spec, str(by_key[g["object"]]["category"])) for g in grasps],
                                             np.int16)}
    for k in RESULT_KEYS:
        kind = bool if k in ("validated", "valid_success", "valid_func_success") else float
        fill = False if kind is bool else np.nan
        records[k] = np.array([kind(g["results"].get(k, fill)) for g in grasps],
                              bool if kind is bool else np.float32)
    config = {"source": "adfg-warp dataset import", "format": fmt, "dir": str(folder.resolve()), "hand": hand}
    plan_hash = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:16]
    store = GraspStore.create(out, hand=spec.name, hand_spec=json.dumps(spec_to_dict(spec)), joint_names=joint_names,
                              dof_names=spec.dof_names, functional_fingers=[f.name for f in spec.functional],
                              loss_terms=list(LOSS_TERMS), scale_count=scale_count, config=config,
                              plan_hash=plan_hash, overwrite=overwrite)
    try:
        store.commit_unit(0, records, rows)
        store.mark_complete()
    finally:
        store.close()
    return {"format": fmt, "dir": str(folder), "out": str(out), "grasps": len(grasps), "objects": len(rows),
            "hand": spec.name}

