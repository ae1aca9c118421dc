"""The six-axis test's settle phase alone, and where it leaves the object and the fingers.

The same simulation the test runs (``validation/six_axis.py``: the squeeze's targets, the worlds, the batches, the
settle steps with the functional-force sampling), stopped after the settle phase: per grasp, the object's canonical
frame in the wrist frame and the hand's joint angles at the last settle step, and the settle motion the test
bounds (``max_settle_displacement`` / ``max_settle_rotation_deg``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.validation.config import SixAxisConfig


class Settled(NamedTuple):
    """Where the settle phase left ``B`` grasps (wrist frame: the wrist is fixed at the origin)."""

    object_p: np.ndarray
    """Object canonical-frame origin [B, 3] [m]."""
    object_quat: np.ndarray
    """Object orientation [B, 4] (xyzw)."""
    joints: np.ndarray
    """Hand joint angles [B, dof] [rad] (independent joints, ``q[:, 9:]`` order)."""
    displacement: np.ndarray
    """Object centre-of-mass motion during the settle phase [B] [m] (the test's ``settle_displacement``)."""
    rotation: np.ndarray
    """Object rotation during the settle phase [B] [rad] (the test's ``settle_rotation``)."""


def settle(spec, assets: Sequence[ObjectAsset], q: np.ndarray, grasp_object: np.ndarray, cfg: SixAxisConfig,
           device: str, *, progress: Callable[[int], None] | None = None) -> Settled:
    """Run the settle phase of grasps ``q [B, 9 + dof]`` on ``assets[grasp_object]`` (at their scale) as the six-axis
    test does and return the :class:`Settled` state. ``progress(n)``: called after each simulation batch of ``n``
    grasps."""
    from adfg_warp.usd.convert import hand_arrays_from_spec
    from adfg_warp.validation.readout import quat_angle
    from adfg_warp.validation.simulation import Simulation
    from adfg_warp.validation.six_axis import _squeeze_objects, simulation_batches
    from adfg_warp.validation.squeeze import squeeze_targets
    from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

    cfg.check()
    q = np.asarray(q, np.float32)
    obj = np.asarray(grasp_object, np.int64).reshape(-1)
    hand = hand_arrays_from_spec(spec)
    hand_usd, func_links = hand_stage(hand, cfg), functional_links(spec, hand)
    closed = squeeze_targets(spec, q, _squeeze_objects(assets, obj, cfg), obj, cfg, device)
    B = len(q)
    out = Settled(np.zeros((B, 3)), np.zeros((B, 4)), np.zeros((B, hand.dof_count)), np.zeros(B), np.zeros(B))
    for chunk in simulation_batches(obj, cfg, device):
        used = np.unique(obj[chunk])
        sim = Simulation(hand, hand_usd, [object_inputs(assets[o], cfg) for o in used],
                         np.searchsorted(used, obj[chunk]), func_links, q[chunk], cfg, device, None, closed[chunk])
        com_start, quat_start = sim.object_pose()
        sim.advance(cfg.settle_steps, None, sample_func=True)  # the test's settle, force sampling included
        com, quat = sim.object_pose()
        coords = sim.state_0.joint_q.numpy().reshape(sim.W, sim.world.coords)[: sim.grasps].astype(np.float64)
        start = sim.world.object_coord
        out.object_p[chunk] = coords[:, start:start + 3]
        out.object_quat[chunk] = coords[:, start + 3:start + 7]
        out.joints[chunk] = coords[:, sim.world.hand.dof_coord]
        out.displacement[chunk] = np.linalg.norm(com - com_start, axis=1)[: sim.grasps]
        out.rotation[chunk] = quat_angle(quat_start, quat)[: sim.grasps]
        if progress is not None:
            progress(len(chunk))
    return out
