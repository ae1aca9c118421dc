"""The optimization loop of synthesis: FK → energy under one ``wp.Tape`` → per-grasp gradients → Adam step.

Kept apart from initialization and filtering so that the loop can be specialised per device (e.g. CUDA graph
capture of a whole step) without touching the rest of the stage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import warp as wp

from adfg_warp.hands.fk import HandFK
from adfg_warp.hands.layout import JOINT_START
from adfg_warp.kernels import optim as optim_kernels
from adfg_warp.losses import GraspEnergy, HandBatch, LossWeights

if TYPE_CHECKING:
    from adfg_warp.synthesis.optimize import SynthContext


def loss_weights(config: dict) -> LossWeights:
    """The :class:`LossWeights` of a synthesis config's ``weights`` section."""
    return LossWeights(**{k: float(v) for k, v in config["weights"].items()})


def hand_batch(fk: HandFK, grasp_object: wp.array, grasp_finger: wp.array) -> HandBatch:
    surface, _ = fk.points("surface")
    anchor_func, _ = fk.points("anchor_func")
    anchor_grasp, _ = fk.points("anchor_grasp")
    contact, _ = fk.points("contact")
    return HandBatch(grasp_object=grasp_object, surface_points=surface, link_X_world=fk.link_q,
                     anchor_func=anchor_func, anchor_grasp=anchor_grasp, contact_points=contact,
                     grasp_finger=grasp_finger)


def optimize(ctx: "SynthContext", q0: np.ndarray, object_index: np.ndarray, finger: np.ndarray) -> tuple:
    """Adam on the weighted energy for ``optimize.steps`` steps; joints projected to their limits every step.

    Returns ``(q [B, 9+dof], energy GraspEnergy, batch HandBatch, finite [B] bool, fk HandFK)`` with the energy and
    batch evaluated at the final ``q``.
    """
    oc = ctx.config["optimize"]
    d, hand = ctx.device, ctx.hand
    B, width = q0.shape
    q = wp.array(q0, dtype=float, device=d, requires_grad=True)
    m = wp.zeros((B, width), dtype=float, device=d)
    v = wp.zeros((B, width), dtype=float, device=d)
    lr = np.concatenate([np.full(3, oc["lr_translation"]), np.full(6, oc["lr_rotation"]),
                         np.full(width - JOINT_START, oc["lr_joints"])]).astype(np.float32)
    lower = np.concatenate([np.full(JOINT_START, -np.inf), hand.joint_lower.numpy()]).astype(np.float32)
    upper = np.concatenate([np.full(JOINT_START, np.inf), hand.joint_upper.numpy()]).astype(np.float32)
    lr_w, lo_w, hi_w = (wp.array(a, dtype=float, device=d) for a in (lr, lower, upper))
    active = wp.ones(B, dtype=wp.int32, device=d)
    finite = wp.ones(B, dtype=wp.int32, device=d)
    grasp_object = wp.array(object_index.astype(np.int32), dtype=wp.int32, device=d)
    grasp_finger = wp.array(finger.astype(np.int32), dtype=wp.int32, device=d)
    fk = HandFK(hand, B, requires_grad=True)
    energy = GraspEnergy(ctx.objects, ctx.geometry, B, weights=loss_weights(ctx.config))
    seed_grad = wp.ones(B, dtype=float, device=d)
    steps = int(oc["steps"])
    check = True
    for step in range(1, steps + 1):
        tape = wp.Tape()
        with tape:
            fk.forward(q)
            batch = hand_batch(fk, grasp_object, grasp_finger)
            total = energy.evaluate(batch, check=check)
        check = False
        tape.backward(grads={total: seed_grad})
        wp.launch(optim_kernels.adam_step_kernel, dim=(B, width),
                  inputs=[lr_w, lo_w, hi_w, float(oc["beta1"]), float(oc["beta2"]), 1.0e-8, step, q.grad, active],
                  outputs=[q, m, v, finite], device=d)
        tape.zero()
    fk.forward(q)
    batch = hand_batch(fk, grasp_object, grasp_finger)
    return q, energy, batch, finite.numpy().astype(bool), fk


