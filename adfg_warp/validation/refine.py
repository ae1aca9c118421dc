"""Settled-grasp refinement (issue 15), the physics side: the six-axis test's settle phase alone, and the settled
state re-expressed as grasp parameters.

The test fixes the wrist at the origin and places the object at the inverse of the grasp's wrist pose
(``validation/world.py: object_pose_in_wrist``). :func:`settle` runs the test's own settle phase (the squeeze's
targets, the worlds, the batches, the settle steps with the functional-force sampling) and reads where the object and
the fingers came to rest. When the closing carries the object to ``T_wo'`` (its canonical frame in the wrist frame),
the grasp that holds it there is the wrist at ``T_ow' = T_wo'⁻¹`` in the object frame (:func:`refined_q`): the object
stays where the dataset has it and the hand moves by the inverse of the object's motion. ``refine_job.py`` measures,
filters and stores the result (``adfg-warp refine``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from adfg_warp.errors import ConfigError
from adfg_warp.hands.layout import make_q
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.rotations import quat_to_matrix
from adfg_warp.validation.config import SixAxisConfig

JOINT_MODES = ("settled", "unpressed", "surface")
"""Joint angles of a refined grasp: ``settled``, where the fingers came to rest; ``unpressed``, those angles opened
by the squeeze's press on every inward-flexion joint (so that the test's own press lands where the object rested);
``surface``, each finger closed again from the unpressed angles until it reaches the object (the contact squeeze's
own closing, without its press): the settled contact without the simulator's contact penetration."""


def wrist_in_object(object_p: np.ndarray, object_quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Wrist pose in the object frame ``(t [B, 3] m, R [B, 3, 3])`` from the object's canonical frame in the wrist
    frame ``(p [B, 3] m, quat xyzw [B, 4])``: the inverse transform, float64."""
    R_wo = quat_to_matrix(np.asarray(object_quat, np.float64).reshape(-1, 4))
    R_ow = np.swapaxes(R_wo, -1, -2)
    p = np.asarray(object_p, np.float64).reshape(-1, 3)
    return -np.einsum("bij,bj->bi", R_ow, p), R_ow


def press_of(cfg) -> float:
    """The squeeze's press [rad] beyond where a finger rests (``squeeze_press`` of ``contact``, ``flex_extra`` of
    ``uniform``); ``balanced`` has none (its offsets are per grasp), so ``unpressed`` refuses it."""
    if cfg.squeeze == "contact":
        return float(cfg.squeeze_press)
    if cfg.squeeze == "uniform":
        return float(cfg.flex_extra)
    raise ConfigError(f"refine joints 'unpressed': six_axis.squeeze {cfg.squeeze!r} has no single press to take "
                      "off; use --joints settled, or squeeze contact or uniform")


def refined_q(object_p: np.ndarray, object_quat: np.ndarray, joints: np.ndarray, lower: np.ndarray,
              upper: np.ndarray, *, flexion: np.ndarray | None = None, press: float = 0.0) -> np.ndarray:
    """Grasp parameters ``[B, 9 + dof]`` (float32) of grasps whose object rests at ``(object_p, object_quat)`` (wrist
    frame) with the fingers at ``joints [B, dof]`` [rad]: the wrist re-expressed in the object frame
    (:func:`wrist_in_object`), joints opened by ``press`` along ``flexion`` (+1 / −1 / 0 per joint; ``None``: not
    opened) and clamped to ``[lower, upper]``."""
    t, R = wrist_in_object(object_p, object_quat)
    j = np.asarray(joints, np.float64).reshape(len(t), -1)
    if flexion is not None:
        j = j - float(press) * np.asarray(flexion, np.float64)[None, :]
    return make_q(t, R, np.clip(j, lower, upper))


def surface_q(spec, q_open: np.ndarray, objects, grasp_object: np.ndarray, cfg, press: float,
              device: str) -> np.ndarray:
    """``q_open`` (unpressed refined grasps, [B, 9 + dof]) with every finger closed from there until it reaches the
    object: :func:`~adfg_warp.validation.squeeze.squeeze_targets` of the ``contact`` squeeze with no press and at
    most ``press`` of closing (a finger still inside at ``q_open`` stays there; one that reaches nothing returns to
    its settled angles). ``objects``: the grasps' :class:`~adfg_warp.validation.squeeze.SqueezeObject` list."""
    from adfg_warp.hands import layout
    from adfg_warp.validation.squeeze import squeeze_targets

    closing = dataclasses.replace(cfg, squeeze="contact", squeeze_press=0.0, squeeze_close_max=float(press))
    out = np.array(q_open, np.float32, copy=True)
    layout.joints(out)[:] = squeeze_targets(spec, q_open, objects, grasp_object, closing, device)
    return out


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
           device: str) -> Settled:
    """Run the settle phase of grasps ``q [B, 9 + dof]`` on ``assets[grasp_object]`` (at their scale) as the six-axis
    test does and return the :class:`Settled` state."""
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
    return out
