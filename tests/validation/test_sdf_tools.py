"""tools/compare_validation.py --detail: the disagreeing grasps of a collider A/B with their failed phase, motion
and functional force, and the agreement per category (stores written directly, no simulation)."""

from __future__ import annotations

import json

import numpy as np
from validation_cases import ENCLOSE, OPEN, allegro_store

from adfg_warp.dataset.store import GraspStore


def _validated(path, success, disp, force):
    store, obj = allegro_store(path)
    store.commit_unit(0, {"object_name": np.array([obj["name"]] * 2, dtype=object), "q": np.stack([ENCLOSE, OPEN]),
                          "scale_factor": np.ones(2, np.float32), "accepted": np.array([True, False]),
                          "functional_finger": np.zeros(2, np.int16)}, [obj])
    success = np.asarray(success)
    GraspStore.open(path).update_grasps(np.arange(2), {
        "validated": np.ones(2, bool), "valid_success": success, "valid_func_success": success & (force > 0.5),
        "valid_displacement": np.asarray(disp, np.float32), "valid_rotation": np.zeros((2, 6), np.float32),
        "valid_func_force": np.asarray(force, np.float32)})


def test_detail_lists_disagreements_with_phase_and_force(tmp_path, capsys):
    import compare_validation  # tools/ is on pytest's pythonpath

    held = np.full(6, 0.001)
    lost_in_y = np.array([0.001, 0.002, 0.05, 0.1, 0.2, 0.3])
    a, b = tmp_path / "mesh.h5", tmp_path / "sdf.h5"
    _validated(a, [True, True], [held, held], np.array([0.0, 3.0]))
    _validated(b, [True, False], [held, lost_in_y], np.array([2.0, 3.0]))
    assert compare_validation.main([str(a), str(b), "--detail"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.strip().splitlines()]
    assert lines[0]["success_agree"] == 1 and lines[0]["func_success_agree"] == 0
    rows = {e["row"]: e for e in lines[1:] if "row" in e}
    assert set(rows) == {0, 1}
    assert rows[0]["differs"] == "func" and rows[0]["a"]["func_force_n"] == 0.0 and rows[0]["b"]["func_force_n"] == 2.0
    assert rows[1]["differs"] == "success func" and not rows[1]["accepted"]
    assert rows[1]["a"]["failed"] == "held" and rows[1]["b"]["failed"] == "+y" and rows[1]["b"]["max_disp_mm"] == 300.0
    per_category = [e for e in lines[1:] if "category" in e and "row" not in e]
    assert per_category == [{"category": per_category[0]["category"], "n": 2, "success_agree": 1,
                             "func_success_agree": 0}]
    per_scale = [e for e in lines[1:] if "scales" in e]  # both grasps have one scale index: one range
    index = rows[0]["scale_index"]
    name = f"{index // 5 * 5}-{index // 5 * 5 + 4}" if index >= 0 else "none"
    assert per_scale == [{"scales": name, "n": 2, "success_agree": 1, "func_success_agree": 0}]
