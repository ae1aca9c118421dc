"""The settle bound of the six-axis test (issue 15): the closing and squeeze may not move the object more than
``max_settle_displacement`` / ``max_settle_rotation_deg``; SR is kept both ways, the settle motion and the failed
phase are stored by ``adfg-warp validate``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_validate_cli import _store
from validation_cases import ENCLOSE, OPEN
from validation_cases import box as _box

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import ConfigError
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.validation.readout import settle_verdict
from adfg_warp.validation.six_axis import SixAxisConfig, validate_grasps

FAST = {"settle_time": 0.1, "phase_time": 0.05}


def test_settle_verdict_values():
    cfg = SixAxisConfig()
    assert (cfg.max_settle_displacement, cfg.max_settle_rotation_deg) == (0.01, 10.0)
    disp = np.array([0.0, 0.0099, 0.0101, 0.0, np.nan, 0.0])
    rot = np.deg2rad([0.0, 9.9, 0.0, 10.1, 0.0, np.nan])
    assert settle_verdict(disp, rot, cfg).tolist() == [True, True, False, False, False, False]


@pytest.mark.parametrize("key", ["max_settle_displacement", "max_settle_rotation_deg"])
def test_bad_settle_bound_is_refused(key):
    with pytest.raises(ConfigError, match=key):
        SixAxisConfig.from_dict({key: 0.0})


def test_tight_bound_fails_a_held_grasp():
    """ENCLOSE holds; its closing moves the box by more than 1 nm, so a 1 nm bound fails it (SR without the
    bound keeps it); the verdict is the unbounded one and the settle motion's."""
    cfg = SixAxisConfig.from_dict({**FAST, "max_settle_displacement": 1e-9})
    spec = load_hand_spec("allegro")
    r = validate_grasps(spec, [_box("far")], np.stack([ENCLOSE, OPEN]), np.zeros(2, np.int64), cfg, "cpu")
    assert r.success_unbounded.tolist() == [True, False]
    assert r.success.tolist() == [False, False] and not r.func_success.any()
    assert np.all(np.isfinite(r.settle_displacement)) and np.all(r.settle_displacement > 1e-9)
    assert np.all(np.isfinite(r.settle_rotation)) and np.all(r.settle_rotation >= 0)
    np.testing.assert_array_equal(r.success, r.success_unbounded & settle_verdict(r.settle_displacement,
                                                                                 r.settle_rotation, cfg))
    assert r.failed_phase.tolist()[0] == -1 and r.failed_phase[1] >= 0


def test_validate_stores_settle_fields(tmp_path, capsys):
    data = tmp_path / "data.h5"
    _store(data)
    sets = [x for k, v in {**FAST, "max_settle_rotation_deg": 1e-7}.items() for x in ("--set", f"six_axis.{k}={v}")]
    assert main(["validate", str(data), "--device", "cpu", "--json", *sets]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["success"] == 0
    g = GraspStore.open(data).read_grasps(["valid_success", "valid_success_unbounded", "valid_failed_phase",
                                           "valid_settle_displacement", "valid_settle_rotation"])
    assert g["valid_success"].tolist() == [False, False]
    assert g["valid_success_unbounded"].tolist() == [True, False]
    assert g["valid_failed_phase"][0] == -1 and g["valid_failed_phase"][1] >= 0
    assert np.all(np.isfinite(g["valid_settle_displacement"]))
    assert np.all(g["valid_settle_rotation"] > np.deg2rad(1e-7))
