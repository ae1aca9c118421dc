"""The closing ramp of the six-axis test (``six_axis.squeeze_ramp_time``, issue 15): the finger targets move linearly
from the grasp's angles to the closed ones over the ramp, then stay closed; 0 (the default) is a step at t = 0."""

from __future__ import annotations

import numpy as np
import pytest
from validation_cases import ENCLOSE, OPEN
from validation_cases import box as _box

from adfg_warp.errors import ConfigError
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.usd.convert import hand_arrays_from_spec
from adfg_warp.validation.simulation import Simulation
from adfg_warp.validation.six_axis import SixAxisConfig, validate_grasps
from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

FAST = {"settle_time": 0.1, "phase_time": 0.05}


@pytest.mark.parametrize("value", [-0.01, 0.11])
def test_bad_ramp_is_refused(value):
    with pytest.raises(ConfigError, match="squeeze_ramp_time"):
        SixAxisConfig.from_dict({**FAST, "squeeze_ramp_time": value})


def _sim(ramp: float) -> Simulation:
    cfg = SixAxisConfig.from_dict({**FAST, "squeeze_ramp_time": ramp})
    spec = load_hand_spec("allegro")
    hand = hand_arrays_from_spec(spec)
    return Simulation(hand, hand_stage(hand, cfg), [object_inputs(_box("far"), cfg)], np.zeros(2, np.int64),
                      functional_links(spec, hand), np.stack([ENCLOSE, OPEN]).astype(np.float32), cfg, "cpu", None)


def test_ramp_targets_follow_the_line():
    """After k steps of a 0.02 s ramp (dt 2 ms: 10 steps) the targets are start + min(1, k / 10) (closed − start),
    start being the initial joint coordinates and closed the step targets of the default."""
    step = _sim(0.0)
    closed = step.control.joint_target_q.numpy().astype(np.float64)
    sim = _sim(0.02)
    start = sim.model.joint_q.numpy().astype(np.float64)
    assert np.abs(closed - start).max() > 0.1  # the squeeze moves some targets
    np.testing.assert_array_equal(sim.control.joint_target_q.numpy(), closed.astype(np.float32))  # before any step
    for k in (1, 4, 10, 12):
        sim.advance(k - sim.step_count, None)
        want = start + min(1.0, k / 10) * (closed - start)
        np.testing.assert_allclose(sim.control.joint_target_q.numpy(), want, atol=1e-6)
    assert sim.ramp is None


def test_ramp_changes_the_closing_and_is_deterministic():
    cfg = {**FAST, "max_settle_displacement": 1.0, "max_settle_rotation_deg": 180.0}
    spec = load_hand_spec("allegro")
    q, obj = np.stack([ENCLOSE, OPEN]), np.zeros(2, np.int64)
    a = validate_grasps(spec, [_box("far")], q, obj, {**cfg, "squeeze_ramp_time": 0.05}, "cpu")
    b = validate_grasps(spec, [_box("far")], q, obj, {**cfg, "squeeze_ramp_time": 0.05}, "cpu")
    c = validate_grasps(spec, [_box("far")], q, obj, cfg, "cpu")
    np.testing.assert_array_equal(a.settle_displacement, b.settle_displacement)
    np.testing.assert_array_equal(a.displacement, b.displacement)
    assert a.settle_displacement[0] != c.settle_displacement[0]  # the solver follows the ramped targets
    assert a.success.tolist() == [True, False]  # ENCLOSE still holds the box, OPEN does not
