"""The optimization loop of synthesis: FK → energy under one ``wp.Tape`` → per-grasp gradients → Adam step.

Kept apart from initialization and filtering so that the loop can be specialised per device. On a CUDA device the
whole step (FK, every loss term, the backward pass, the Adam update) is recorded once as a CUDA graph and replayed
``steps − 1`` times: no Python, no launch overhead and no host synchronisation inside the loop. The Adam step count
lives on the device (``kernels/optim.py: adam_step_counted_kernel``) so the replayed graph sees the right bias
correction. The CPU path runs the same launches eagerly and gives the same results.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import warp as wp

from adfg_warp.energy import GraspEnergy, HandBatch
from adfg_warp.errors import ConfigError
from adfg_warp.hands.fk import HandFK
from adfg_warp.hands.layout import JOINT_START, ROTATION, TRANSLATION, joint_slice
from adfg_warp.kernels import optim as optim_kernels
from adfg_warp.synthesis.context import SynthContext
from adfg_warp.synthesis.opposition import opposition_patches

ADAM_EPS = 1.0e-8
"""Adam's denominator guard (``kernels/optim.py`` ``eps``)."""


class OptimizeResult(NamedTuple):
    """The optimized batch; ``energy`` and ``batch`` are evaluated at the final ``q``."""

    q: wp.array
    """Final parameters ``[B, 9 + dof]`` (hands/layout.py)."""
    energy: GraspEnergy
    batch: HandBatch
    """FK's world-space hand data at ``q``."""
    finite: np.ndarray
    """Grasps whose gradients stayed finite at every step [B], bool."""


def hand_batch(fk: HandFK, grasp_object: wp.array, grasp_finger: wp.array,
               patch: tuple[wp.array, wp.array] | None = None) -> HandBatch:
    """FK's point sets of the last ``fk.forward`` as a :class:`HandBatch` (launches the point transforms)."""
    surface, _ = fk.points("surface")
    anchor_func, _ = fk.points("anchor_func")
    anchor_grasp, _ = fk.points("anchor_grasp")
    contact, _ = fk.points("contact")
    return HandBatch(grasp_object=grasp_object, surface_points=surface, link_X_world=fk.link_q,
                     anchor_func=anchor_func, anchor_grasp=anchor_grasp, contact_points=contact,
                     grasp_finger=grasp_finger, patch_link=patch[0] if patch else None,
                     patch_weight=patch[1] if patch else None)


def lr_schedule(steps: int, lr_final: float) -> np.ndarray:
    """Learning-rate multipliers ``[steps]``: cosine decay from 1 at the first step to ``lr_final`` at the last
    (all ones when ``lr_final`` is 1)."""
    steps = max(int(steps), 1)
    t = np.arange(steps) / max(steps - 1, 1)
    return (lr_final + (1.0 - lr_final) * 0.5 * (1.0 + np.cos(np.pi * t))).astype(np.float32)


def use_cuda_graph(device: str, config: dict) -> bool:
    """Whether :func:`optimize` captures its step as a CUDA graph: on CUDA devices unless the config's
    ``optimize.cuda_graph`` is false."""
    return wp.get_device(device).is_cuda and bool(config["optimize"].get("cuda_graph", True))


class AdamProgram:
    """Buffers and launches of one optimization step for a batch of ``B`` grasps (see the module docstring).

    ``step(check)`` runs one step eagerly; ``run(steps, graph)`` runs ``steps`` steps (the first eagerly, the
    rest by graph replay when ``graph``). ``q [B, 9+dof]`` holds the current parameters.
    """

    def __init__(self, ctx: SynthContext, q0: np.ndarray, object_index: np.ndarray, finger: np.ndarray,
                 option: np.ndarray | None = None):
        oc = ctx.config["optimize"]
        self.device = d = ctx.device
        hand = ctx.hand
        B, width = q0.shape
        self.grasp_count, self.width = B, width
        self.q = wp.array(np.asarray(q0, np.float32), dtype=float, device=d, requires_grad=True)
        self.m = wp.zeros((B, width), dtype=float, device=d)
        self.v = wp.zeros((B, width), dtype=float, device=d)
        joints = joint_slice(width - JOINT_START)
        lr, lower, upper = np.empty(width), np.full(width, -np.inf), np.full(width, np.inf)
        lr[TRANSLATION], lr[ROTATION], lr[joints] = oc["lr_translation"], oc["lr_rotation"], oc["lr_joints"]
        lower[joints], upper[joints] = hand.joint_lower.numpy(), hand.joint_upper.numpy()
        self.lr, self.lower, self.upper = (wp.array(a.astype(np.float32), dtype=float, device=d)
                                           for a in (lr, lower, upper))
        self.beta1, self.beta2 = float(oc["beta1"]), float(oc["beta2"])
        self.lr_scale = wp.array(lr_schedule(int(oc["steps"]), float(oc.get("lr_final", 1.0))), dtype=float, device=d)
        self.step_count = wp.array([1], dtype=wp.int32, device=d)
        self.active = wp.ones(B, dtype=wp.int32, device=d)
        self.finite = wp.ones(B, dtype=wp.int32, device=d)
        self.grasp_object = wp.array(np.asarray(object_index, np.int32), dtype=wp.int32, device=d)
        self.grasp_finger = wp.array(np.asarray(finger, np.int32), dtype=wp.int32, device=d)
        self.patch = opposition_patches(ctx, option)
        self.fk = HandFK(hand, B, requires_grad=True)
        self.energy = GraspEnergy(ctx.objects, ctx.geometry, B, weights=ctx.loss.weights, options=ctx.loss.options)
        self.seed_grad = wp.ones(B, dtype=float, device=d)
        self.graph = None
        self.graph_used = False

    def adam_update(self) -> None:
        """The Adam update of ``q`` from ``q.grad`` (one launch; the step counter is not advanced)."""
        wp.launch(optim_kernels.adam_step_counted_kernel, dim=(self.grasp_count, self.width),
                  inputs=[self.lr, self.lower, self.upper, self.lr_scale, self.beta1, self.beta2, ADAM_EPS,
                          self.step_count, self.q.grad, self.active],
                  outputs=[self.q, self.m, self.v, self.finite], device=self.device)

    def step(self, check: bool = False) -> None:
        """One step: FK + energy on a fresh tape, backward with unit per-grasp seeds, Adam, zero the gradients.
        No allocation and no host sync unless ``check`` (so it can be captured)."""
        tape = wp.Tape()
        with tape:
            self.fk.forward(self.q)
            batch = hand_batch(self.fk, self.grasp_object, self.grasp_finger, self.patch)
            total = self.energy.evaluate(batch, check=check)
        tape.backward(grads={total: self.seed_grad})
        self.adam_update()
        wp.launch(optim_kernels.step_advance_kernel, dim=1, outputs=[self.step_count], device=self.device)
        tape.zero()

    def capture(self) -> None:
        """Record one :meth:`step` as a CUDA graph (call after one eager step, which loads every module)."""
        with wp.ScopedCapture(device=self.device, force_module_load=False) as capture:
            self.step(check=False)
        self.graph = capture.graph

    def run(self, steps: int, graph: bool) -> None:
        """``steps`` optimization steps from the current state."""
        if steps < 1:
            return
        if steps > self.lr_scale.shape[0]:
            raise ConfigError(f"optimize.steps: {steps} steps asked of a program built for {self.lr_scale.shape[0]}; "
                              "build the program with the config that sets optimize.steps")
        self.step(check=True)
        if steps == 1:
            return
        if graph:
            if self.graph is None:
                self.capture()
            for _ in range(steps - 1):
                wp.capture_launch(self.graph)
            self.graph_used = True
        else:
            for _ in range(steps - 1):
                self.step(check=False)

    def final_batch(self) -> HandBatch:
        """FK at the current ``q`` and its :class:`HandBatch` (outside any tape)."""
        self.fk.forward(self.q)
        return hand_batch(self.fk, self.grasp_object, self.grasp_finger, self.patch)


def optimize(ctx: SynthContext, q0: np.ndarray, object_index: np.ndarray, finger: np.ndarray, *,
             graph: bool | None = None, option: np.ndarray | None = None) -> OptimizeResult:
    """Adam on the weighted energy for ``optimize.steps`` steps; joints projected to their limits every step.

    ``graph``: capture the step as a CUDA graph (default :func:`use_cuda_graph`; ignored on the CPU). ``option``:
    the grasps' GF options, which choose each grasp's opposition patch (without them that term is off).
    """
    program = AdamProgram(ctx, q0, object_index, finger, option)
    if graph is None:
        graph = use_cuda_graph(ctx.device, ctx.config)
    graph = bool(graph) and wp.get_device(ctx.device).is_cuda
    program.run(int(ctx.config["optimize"]["steps"]), graph)
    batch = program.final_batch()
    return OptimizeResult(program.q, program.energy, batch, program.finite.numpy().astype(bool))
