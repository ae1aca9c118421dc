"""``adfg-warp dataset report`` on a tiny hand-written file: every figure checked against the rows it was made of."""

from __future__ import annotations

import json

import numpy as np
import pytest
from validation_cases import ENCLOSE, allegro_store

from adfg_warp.cli import main
from adfg_warp.dataset.report import dataset_report
from adfg_warp.dataset.store import REJECT_REASONS

BIT = {name: 1 << i for i, name in enumerate(REJECT_REASONS)}


def _write(path, *, keep_rejected: bool = True) -> None:
    """8 grasps of one 'test' object at scales 0, 1, 7, 14 of 15 (2 each). Rows: accepted 0, 2, 3, 4, 6, 7; row 1
    fails d_ip, row 5 d_f and d_g. Validated: 0 (held), 2 (held, closing moved it 2 cm: settle failure), 3 (failed
    +y, phase 2), 4 (held, functional), 6 (failed -z), 7 not validated."""
    store, obj = allegro_store(path, scale_count=15)
    n = 8
    mask = np.zeros(n, np.uint8)
    mask[1] = BIT["d_ip"]
    mask[5] = BIT["d_f"] | BIT["d_g"]
    validated = np.array([1, 0, 1, 1, 1, 0, 1, 0], bool)
    held = np.array([1, 0, 1, 0, 1, 0, 0, 0], bool)
    success = held & (np.arange(n) != 2)
    grasps = {"object_name": np.array([obj["name"]] * n, dtype=object), "q": np.tile(ENCLOSE, (n, 1)),
              "scale_factor": np.ones(n, np.float32), "scale_index": np.array([0, 0, 1, 1, 7, 7, 14, 14], np.int16),
              "accepted": mask == 0, "reject_mask": mask, "functional_finger": np.zeros(n, np.int16),
              "validated": validated, "valid_success": success, "valid_success_unbounded": held,
              "valid_func_success": np.arange(n) == 4,
              "valid_failed_phase": np.array([-1, -1, -1, 2, -1, -1, 5, -1], np.int8),
              "valid_settle_displacement": np.where(validated, [0.001, 0, 0.02, 0.003, 0.004, 0, 0.005, 0], np.nan),
              "valid_settle_rotation": np.where(validated, np.deg2rad([1, 0, 20, 2, 3, 0, 4, 0]), np.nan)}
    keep = np.ones(n, bool) if keep_rejected else mask == 0
    grasps = {k: v[keep] for k, v in grasps.items()}
    store.commit_unit(0, grasps, [obj], synthesized=mask)
    store.mark_complete()


def _group(report, scales):
    return next(g for g in report["groups"] if g["scales"] == scales)


def test_report_figures(tmp_path):
    path = tmp_path / "d.h5"
    _write(path)
    r = dataset_report(str(path))
    assert r["all_synthesized_stored"] and [g["scales"] for g in r["groups"]] == ["all", "0-1", "7", "14"]
    a = _group(r, "all")
    assert (a["synthesized"], a["accepted"], a["validated"]) == (8, 6, 5)
    assert a["failed"] == {"d_g": 1, "d_f": 1, "d_ip": 1, "d_sp": 0, "non_finite": 0}
    assert a["sr"] == pytest.approx(2 / 5) and a["sr_unbounded"] == pytest.approx(3 / 5)
    assert a["sr_func"] == pytest.approx(1 / 5)
    assert a["failed_phase"] == {"+x": 0, "-x": 0, "+y": 1, "-y": 0, "+z": 0, "-z": 1, "settle": 1}
    assert a["settle_displacement_mm"] == {"p50": 4.0, "p90": pytest.approx(14.0), "p100": 20.0}
    assert a["settle_rotation_deg"]["p100"] == pytest.approx(20.0)
    low = _group(r, "0-1")  # rows 0-3
    assert (low["synthesized"], low["accepted"], low["validated"], low["accepted_rate"]) == (4, 3, 3, 0.75)
    assert low["sr"] == pytest.approx(1 / 3) and low["sr_unbounded"] == pytest.approx(2 / 3)
    top = _group(r, "14")  # rows 6, 7
    assert top["validated"] == 1 and top["sr"] == 0.0 and top["failed_phase"]["-z"] == 1
    assert r["overall"]["synthesized"] == 8 and r["overall"]["accepted_rate"] == 0.75
    per = dataset_report(str(path), per_scale=True)
    assert [g["scales"] for g in per["groups"]] == ["all", "0", "1", "7", "14"]


def test_report_without_rejected_rows(tmp_path):
    """Rejected grasps not stored: the groups have no synthesis figures, the overall row has the writer's counts."""
    path = tmp_path / "d.h5"
    _write(path, keep_rejected=False)
    r = dataset_report(str(path))
    assert not r["all_synthesized_stored"]
    assert _group(r, "all")["synthesized"] is None and _group(r, "all")["stored"] == 6
    assert r["overall"]["synthesized"] == 8 and r["overall"]["failed"]["d_ip"] == 1


def test_report_cli_text_and_json(tmp_path, capsys):
    path = tmp_path / "d.h5"
    _write(path)
    assert main(["dataset", "report", str(path)]) == 0
    text = capsys.readouterr().out
    assert "SR_ub" in text and "settle" in text and text.count("\n") >= 6
    assert main(["dataset", "report", str(path), "--json", "--per-scale"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["per_scale"] and out["overall"]["validated"] == 5
    assert main(["dataset", "report", str(tmp_path / "missing.h5")]) == 2
