"""A settled simulation state → grasp parameters: the wrist pose in the settled object's frame, the settled joints.

The six-axis test fixes the wrist at the origin and places the object at the inverse of the grasp's wrist pose
(``validation/world.py: object_pose_in_wrist``). When the closing carries the object to ``T_wo'`` (its canonical
frame in the wrist frame), the grasp that holds it there is the wrist at ``T_ow' = T_wo'⁻¹`` in the object frame:
the object stays where the dataset has it and the hand moves by the inverse of the object's motion.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from adfg_warp.errors import ConfigError
from adfg_warp.hands.layout import make_q
from adfg_warp.rotations import quat_to_matrix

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
