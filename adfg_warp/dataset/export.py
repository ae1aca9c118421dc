"""Dataset statistics (``dataset stats``) and the pre-issue-20 export layout :func:`export_dataset`.

``dataset export --format dexgraspbench|dexgraspnet`` writes what those tools load (``adfg_warp/interop/``);
:func:`export_dataset` is the earlier layout, which DexGraspBench cannot load, kept for its callers in
``tests/dataset/test_store.py`` and ``tests/dataset/test_integrity.py``."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from adfg_warp.dataset.store import REJECT_REASONS, GraspStore
from adfg_warp.errors import DatasetError
from adfg_warp.interop.dexgraspnet import matrix_to_euler_sxyz as _matrix_to_euler_sxyz
from adfg_warp.rotations import quat_to_matrix

EXPORT_FORMATS = ("dexgraspnet", "dexgraspbench")


def dataset_stats(path: str | Path) -> dict:
    """Counts per (hand, category, scale index), pass rate per filter, metric means, validation success rates.

    Filter pass rates are over every grasp synthesized (``basis: "synthesized"``, from the per-unit counts the
    writer stored, rejected grasps included even when they were not kept); a file without those counts gives them
    over its stored rows (``basis: "stored rows"``), which without ``--keep-rejected`` are the accepted ones only.
    """
    store = GraspStore.open(path)
    attrs = store.attrs()
    objects = store.read_objects()
    g = store.read_grasps(["object_index", "scale_index", "accepted", "reject_mask", "d_g", "d_f", "d_ip", "d_sp",
                           "validated", "valid_success", "valid_func_success"])
    counts = store.read_progress()["synthesized"]
    total = len(g["accepted"])
    hand = str(attrs.get("hand", "?"))
    categories = objects["category"][g["object_index"]] if total else np.array([], dtype=object)
    cells: dict[str, dict] = defaultdict(lambda: {"grasps": 0, "accepted": 0, "validated": 0, "success": 0,
                                                  "func_success": 0})
    for cat, scale, acc, val, ok, fok in zip(categories, g["scale_index"], g["accepted"], g["validated"],
                                            g["valid_success"], g["valid_func_success"]):
        cell = cells[f"{hand}/{cat}/scale{int(scale):02d}"]
        cell["grasps"] += 1
        cell["accepted"] += int(acc)
        cell["validated"] += int(val)
        cell["success"] += int(val and ok)
        cell["func_success"] += int(val and fok)
    for cell in cells.values():
        cell["sr"] = cell["success"] / cell["validated"] if cell["validated"] else None
        cell["sr_func"] = cell["func_success"] / cell["validated"] if cell["validated"] else None
    known = len(counts) > 0 and bool(np.all(counts[:, 0] >= 0))
    basis = "synthesized" if known else "stored rows"
    synthesized = int(counts[:, 0].sum()) if known else total
    filters = {}
    for bit, name in enumerate(REJECT_REASONS):
        failed = int(counts[:, 2 + bit].sum()) if known else int(np.count_nonzero(g["reject_mask"] & (1 << bit)))
        filters[name] = {"failed": failed, "pass_rate": (1.0 - failed / synthesized) if synthesized else None}
    accepted = g["accepted"].astype(bool)
    means = {}
    for name in ("d_g", "d_f", "d_ip", "d_sp"):
        values = g[name][np.isfinite(g[name])]
        acc_values = g[name][accepted & np.isfinite(g[name])]
        means[name] = {"mean_all": float(values.mean()) if len(values) else None,
                       "mean_accepted": float(acc_values.mean()) if len(acc_values) else None}
    validated = g["validated"].astype(bool)
    synth_accepted = int(counts[:, 1].sum()) if known else int(accepted.sum())
    return {
        "file": str(path), "hand": hand, "complete": bool(attrs.get("complete", False)), "grasps": total,
        "accepted": int(accepted.sum()), "objects": len(objects["name"]), "filters": filters, "metrics": means,
        "filter_basis": basis, "synthesized": synthesized, "synthesized_accepted": synth_accepted,
        "pass_rate": synth_accepted / synthesized if synthesized else None,
        "validated": int(validated.sum()),
        "sr": float(g["valid_success"][validated].mean()) if validated.any() else None,
        "sr_func": float(g["valid_func_success"][validated].mean()) if validated.any() else None,
        "cells": dict(sorted(cells.items())),
    }


def _write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    lines = [f"v {v[0]:.6f} {v[1]:.6f} {v[2]:.6f}" for v in vertices]
    lines += [f"f {f[0] + 1} {f[1] + 1} {f[2] + 1}" for f in faces]
    path.write_text("\n".join(lines) + "\n")


def export_dataset(path: str | Path, fmt: str, out: str | Path, *, accepted_only: bool = True) -> dict:
    """The pre-issue-20 layout (not what ``dataset export`` writes; see the module docstring); returns a summary.

    ``dexgraspnet``: ``OUT/<object>.npy`` holding a list of dicts ``{"scale": s, "qpos": {...}}`` where ``qpos`` has
    ``WRJTx/y/z`` (wrist translation [m]), ``WRJRx/y/z`` (static x-y-z Euler angles [rad]) and every named joint.
    ``scale`` is the factor applied to the exported mesh ``OUT/meshes/<object>.obj``.
    ``dexgraspbench``: ``OUT/<object>/scale<k>.npy`` holding a dict with ``obj_path``, ``obj_scale`` (factor),
    ``obj_pose`` (identity: grasps are in the object's frame, [x y z qw qx qy qz]), ``grasp_qpos`` [N, 7 + J]
    (wrist position, wrist quaternion w-first, joints in ``joint_names`` order), ``joint_names``, ``grasp_error``
    (d_g, d_f, d_ip, d_sp per grasp), ``obj_raw_to_canonical`` (4x4, below). Pre-grasp and squeeze poses are not
    produced by adfg-warp and are omitted.
    Both: ``OUT/objects.json`` maps each exported object to its mesh, category, source and ``raw_to_canonical``
    (4x4: ``x_mesh = A[:3, :3] @ x_raw + A[:3, 3]`` from the ingested file's coordinates to the exported mesh;
    identity for procedural objects), so results can be mapped back onto the original mesh.
    """
    if fmt not in EXPORT_FORMATS:
        raise DatasetError(f"--format {fmt!r}: choose one of {', '.join(EXPORT_FORMATS)}")
    store = GraspStore.open(path)
    attrs = store.attrs()
    joint_names = list(attrs["joint_names"])
    objects = store.read_objects()
    g = store.read_grasps(["object_index", "scale_index", "scale_factor", "wrist_translation", "wrist_quat",
                           "joint_angles", "accepted", "d_g", "d_f", "d_ip", "d_sp"])
    keep = g["accepted"].astype(bool) if accepted_only else np.ones(len(g["accepted"]), bool)
    out = Path(out)
    (out / "meshes").mkdir(parents=True, exist_ok=True)
    written = []
    for obj in np.unique(g["object_index"][keep]):
        name = str(objects["name"][obj])
        vertices, faces, _ = store.object_mesh(int(obj))
        mesh_path = out / "meshes" / f"{name}.obj"
        _write_obj(mesh_path, vertices, faces)
        rows = np.flatnonzero(keep & (g["object_index"] == obj))
        if fmt == "dexgraspnet":
            rot = quat_to_matrix(g["wrist_quat"][rows].astype(np.float64))
            euler = _matrix_to_euler_sxyz(rot)
            records = []
            for i, row in enumerate(rows):
                qpos = {"WRJTx": float(g["wrist_translation"][row, 0]), "WRJTy": float(g["wrist_translation"][row, 1]),
                        "WRJTz": float(g["wrist_translation"][row, 2]), "WRJRx": float(euler[i, 0]),
                        "WRJRy": float(euler[i, 1]), "WRJRz": float(euler[i, 2])}
                qpos.update({n: float(a) for n, a in zip(joint_names, g["joint_angles"][row])})
                records.append({"scale": float(g["scale_factor"][row]), "qpos": qpos})
            target = out / f"{name}.npy"
            np.save(target, np.array(records, dtype=object), allow_pickle=True)
            written.append(target)
        else:
            for scale in np.unique(g["scale_index"][rows]):
                sel = rows[g["scale_index"][rows] == scale]
                quat_wxyz = g["wrist_quat"][sel][:, [3, 0, 1, 2]]
                record = {
                    "obj_path": str(mesh_path.resolve()), "obj_scale": float(g["scale_factor"][sel[0]]),
                    "obj_pose": np.array([0, 0, 0, 1, 0, 0, 0], np.float32),
                    "grasp_qpos": np.concatenate([g["wrist_translation"][sel], quat_wxyz, g["joint_angles"][sel]], 1),
                    "joint_names": joint_names,
                    "grasp_error": np.stack([g[k][sel] for k in ("d_g", "d_f", "d_ip", "d_sp")], axis=1),
                    "obj_raw_to_canonical": objects["raw_to_canonical"][obj],
                }
                target = out / name / f"scale{int(scale):02d}.npy"
                target.parent.mkdir(parents=True, exist_ok=True)
                np.save(target, record, allow_pickle=True)
                written.append(target)
    exported = [int(o) for o in np.unique(g["object_index"][keep])]
    catalogue = {str(objects["name"][o]): {
        "mesh": f"meshes/{objects['name'][o]}.obj", "category": str(objects["category"][o]),
        "source": str(objects["source"][o]), "raw_to_canonical": objects["raw_to_canonical"][o].tolist()}
        for o in exported}
    (out / "objects.json").write_text(json.dumps(catalogue, indent=2))
    summary = {"format": fmt, "out": str(out), "files": len(written), "grasps": int(keep.sum())}
    (out / "export.json").write_text(json.dumps(summary, indent=2))
    return summary
