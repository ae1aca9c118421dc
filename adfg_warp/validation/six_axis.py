"""The six-axis force test in Newton: does a grasp hold a 1 kg object against 10 N pushes along ±x, ±y, ±z?

One Newton world per grasp (``ModelBuilder.replicate``), zero gravity. Every world holds the hand (from our USD
articulation, wrist fixed at the world origin) and the grasp's object (from our object USD: one free 1 kg body whose
collider is the triangle mesh, placed at the inverse of the grasp's wrist pose). Finger joints are PD-driven to the
squeeze's targets (``squeeze``, ``validation/squeeze.py``: ``contact``, the default, each finger closed until it
reaches the object, then ``squeeze_press`` beyond; ``uniform``, the grasp's angles plus ``flex_extra`` rad on every
inward-flexion joint; ``balanced``, per-grasp targets whose contact forces cancel on the object; signs from the hand
spec, clamped to limits).
After a settle phase the object receives ``force`` N along each of the six axes in turn (one phase each). A grasp
succeeds when the settle phase moved the object less than ``max_settle_displacement`` / ``max_settle_rotation_deg``
from its grasp pose and, at the end of every phase, the object's centre of mass is within ``max_displacement`` of its
settled position and its orientation within ``max_rotation_deg`` (``success_unbounded``: the same without the settle
bound). SR_func additionally needs the functional finger's contact
force on the object's functional part, averaged over the second half of the settle phase, above
``func_force_threshold``. Physics: SolverMuJoCo on mujoco_warp (the same code path on CPU and CUDA), contacts from
the collider that ``collider`` names (``mesh``: Newton's collision pipeline, primitives against the object's
triangles, so concave parts stay concave).

Grasps are sorted by object and chunked into batches (``worlds_per_batch`` on the CPU, ``worlds_per_batch_cuda`` on
CUDA, at most what the deterministic triangle-pair budget allows); one batch is one simulation, whose worlds may hold
different objects. Worlds never interact, so a grasp's result does not depend on its batch companions. With the sdf
collider one simulation is built and reused by every batch (``Simulation.load``; same results, no rebuild).

This module holds the entry points; the parts live beside it: ``config`` (:class:`SixAxisConfig`,
:class:`SixAxisResult`), ``world`` (USD stages, object inputs, world template and initial state), ``colliders``
(contacts), ``simulation`` (stepping, CUDA graph, the phases) and ``readout`` (verdicts, functional force).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import warp as wp

from adfg_warp.errors import SimulationError
from adfg_warp.hands import layout
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.timing import stage_of
from adfg_warp.usd.convert import hand_arrays_from_spec
from adfg_warp.validation.config import (
    AXES,
    AXIS_NAMES,
    DETERMINISTIC_TRIANGLE_PAIRS,
    SixAxisConfig,
    SixAxisResult,
)
from adfg_warp.validation.simulation import Simulation, simulate
from adfg_warp.validation.squeeze import SqueezeObject, squeeze_object, squeeze_targets
from adfg_warp.validation.world import (
    ObjectBody,
    ObjectInputs,
    collision_asset,
    functional_links,
    hand_stage,
    object_bodies,
    object_inputs,
    object_pose_in_wrist,
)

__all__ = ["AXES", "AXIS_NAMES", "DETERMINISTIC_TRIANGLE_PAIRS", "SixAxisConfig", "SixAxisResult", "collision_asset",
           "contact_probe", "object_pose_in_wrist", "simulation_batches", "validate_grasps"]


def validate_grasps(hand_spec, assets: Sequence[ObjectAsset], grasps_q: np.ndarray, grasp_object: np.ndarray,
                    config: SixAxisConfig | dict | None = None, device: str = "cpu", *,
                    grasp_finger: np.ndarray | None = None, recorder=None, on_batch=None,
                    times=None, progress=None, reuse: bool = True) -> SixAxisResult:
    """Run the six-axis test on a batch of grasps; a pure function of its inputs.

    Args:
        hand_spec: :class:`~adfg_warp.hands.spec.HandSpec`.
        assets: Objects at their scale (metres, canonical frame), indexed by ``grasp_object``.
        grasps_q: Grasp parameters, [B, 9 + dof] (docs/conventions.md: wrist pose in the object frame, joints).
        grasp_object: Index into ``assets`` per grasp, [B] int.
        config: :class:`SixAxisConfig` or its dict form (``configs/validation.yaml`` → ``six_axis``).
        device: Warp device alias.
        grasp_finger: Index of the functional finger per grasp (into ``hand_spec.functional``), [B]; −1 or ``None``:
            the strongest functional finger counts.
        recorder: Optional callable ``recorder(model, state, time)`` called every ``recorder.every`` steps of the
            first simulation batch (e.g. :class:`adfg_warp.validation.record.UsdRecorder`).
        on_batch: Optional callable ``on_batch(indices, result)`` after each simulation: ``indices`` are the grasps
            it simulated, whose rows of ``result`` are final (``result.take(indices)``); e.g. to store or report
            results batch by batch.
        times: Optional :class:`~adfg_warp.timing.StageTimes`; accumulates ``build`` (Newton model, solver and
            collision pipeline), ``settle`` and ``push`` (the six force phases) seconds.
        progress: Optional callable ``progress(grasps, phase)``, called with ``(0.0, "build")`` before each
            simulation's preparation (object stages, Newton model, solver, collider) and after every simulation
            step with the grasps' worth of the test that step did (``worlds / config.test_steps``; the calls of a run
            add up to ``B``) and its phase (``settle`` or an axis name of :data:`AXIS_NAMES`); on the host and
            without a device sync, e.g. to move a progress bar during a long batch.
        reuse: With ``collider: sdf``, build one simulation (the first batch's size) and reuse it for every batch
            (:meth:`~adfg_warp.validation.simulation.Simulation.load`: same results, no model, solver or graph
            built again); ``False`` builds one per batch, as the mesh collider always does.
    Returns:
        :class:`SixAxisResult`.
    """
    cfg = config if isinstance(config, SixAxisConfig) else SixAxisConfig.from_dict(config)
    cfg.check()
    hand = hand_arrays_from_spec(hand_spec)
    q = np.asarray(grasps_q, dtype=np.float32)
    obj = np.asarray(grasp_object, dtype=np.int64).reshape(-1)
    B = q.shape[0] if q.ndim == 2 else -1
    width = layout.q_width(hand.dof_count)
    if q.ndim != 2 or q.shape[1] != width:
        raise SimulationError(f"grasps q has shape {q.shape}; hand {hand.name!r} needs [B, {width}]")
    if obj.shape != (B,):
        raise SimulationError(f"grasp_object has shape {obj.shape}; expected [{B}] (one object index per grasp)")
    if B and (obj.min() < 0 or obj.max() >= len(assets)):
        raise SimulationError(f"grasp_object indexes objects outside 0..{len(assets) - 1}")
    if not np.all(np.isfinite(q)):
        raise SimulationError("grasps q contains NaN or inf; drop those rows before validation")
    finger = np.full(B, -1, dtype=np.int64) if grasp_finger is None else np.asarray(grasp_finger, np.int64)
    if finger.shape != (B,):
        raise SimulationError(f"grasp_finger has shape {finger.shape}; expected [{B}]")

    result = SixAxisResult.empty(B)
    if B == 0:
        return result
    hand_usd = hand_stage(hand, cfg)
    func_links = functional_links(hand_spec, hand)
    closed = squeeze_targets(hand_spec, q, _squeeze_objects(assets, obj, cfg), obj, cfg, device)
    inputs: dict[int, ObjectInputs] = {}
    bodies: dict[int, ObjectBody] = {}
    batches = simulation_batches(obj, cfg, device)
    sim = None  # collider sdf: one simulation of the first batch's size, reused by every batch (Simulation.load)
    stage = stage_of(times)
    for k, chunk in enumerate(batches):
        if progress is not None:
            progress(0.0, "build")
        used = np.unique(obj[chunk])
        for cache in (inputs, bodies):
            for o in [o for o in cache if o < used[0]]:
                del cache[o]  # batches follow object order: never needed again
        for o in used:
            if o not in inputs:
                inputs[o] = object_inputs(assets[o], cfg)
        objects, world_object = [inputs[o] for o in used], np.searchsorted(used, obj[chunk])
        if cfg.collider == "sdf" and reuse:
            with stage("build"):
                if sim is None:  # built with one object in every world (one world template), then loaded
                    sim = Simulation(hand, hand_usd, objects[:1], np.zeros(len(chunk), np.int64), func_links,
                                     q[chunk], cfg, device, None, closed[chunk], worlds=len(batches[0]))
                new = [o for o in used if o not in bodies]
                bodies.update(zip(new, object_bodies([inputs[o].stage for o in new], cfg, device), strict=True))
                sim.load(objects, world_object, q[chunk], closed[chunk], [bodies[o] for o in used],
                         recorder if k == 0 else None)
        out = simulate(hand, hand_usd, objects, world_object, func_links, q[chunk], finger[chunk], cfg, device,
                       recorder if k == 0 else None, times, progress, closed[chunk], sim=sim)
        for key, value in out.items():
            getattr(result, key)[chunk] = value
        result.func_success[chunk] = result.success[chunk] & (result.func_force[chunk] > cfg.func_force_threshold)
        if on_batch is not None:
            on_batch(chunk, result)
    return result


def _squeeze_objects(assets: Sequence[ObjectAsset], grasp_object: np.ndarray,
                     cfg: SixAxisConfig) -> list[SqueezeObject | None] | None:
    """What the ``balanced`` and ``contact`` squeezes need of the objects the grasps use (``None`` for the others,
    and for every object under the ``uniform`` squeeze)."""
    if cfg.squeeze == "uniform":
        return None
    used = set(np.unique(grasp_object).tolist())
    return [squeeze_object(a.vertices, a.faces) if o in used else None for o, a in enumerate(assets)]


def simulation_batches(grasp_object: np.ndarray, config: SixAxisConfig, device: str) -> list[np.ndarray]:
    """How :func:`validate_grasps` splits grasps into simulations: indices sorted by object (stable), chunked into
    ``config.batch_size(device)``. One simulation per chunk; its worlds may hold different objects (same bodies and
    joints, per-world collision meshes and mass properties)."""
    order = np.argsort(np.asarray(grasp_object), kind="stable")
    size = config.batch_size(device)
    return [order[start:start + size] for start in range(0, len(order), size)]


def contact_probe(hand_spec, asset: ObjectAsset, grasps_q: np.ndarray, config: SixAxisConfig | dict | None = None,
                  device: str = "cpu", steps: int = 5) -> dict[str, float]:
    """Collision and solver load of one simulation of ``grasps_q`` (one world each) on ``asset``, for sizing buffers
    and choosing ``collider_max_faces``: after one warm-up step, ``steps`` steps with collide and solve timed apart
    (device synchronised). Returns ``worlds``, ``collider_faces``, ``triangle_pairs`` (narrow-phase pairs of the last
    step; Newton drops pairs beyond ``max_triangle_pairs``), ``max_triangle_pairs``, ``contact_candidates`` and
    ``dropped_candidates`` (mesh contact candidates before reduction, held in a buffer of ``max_triangle_pairs``
    entries; the excess is dropped), ``contacts`` (the collider's :meth:`load`), ``collider``, ``collide_ms`` and
    ``solve_ms`` per step."""
    import time

    cfg = config if isinstance(config, SixAxisConfig) else SixAxisConfig.from_dict(config)
    hand = hand_arrays_from_spec(hand_spec)
    q = np.asarray(grasps_q, dtype=np.float32)
    collider = collision_asset(asset, cfg.collider_max_faces) or asset
    sim = Simulation(hand, hand_stage(hand, cfg), [object_inputs(asset, cfg, collider)], np.zeros(len(q), np.int64),
                     functional_links(hand_spec, hand), q, cfg, device, None)
    sim._step(False)
    collide = solve = 0.0
    for _ in range(max(1, steps)):
        wp.synchronize_device(device)
        t0 = time.perf_counter()
        sim.collider.collide(sim.state_0)
        wp.synchronize_device(device)
        t1 = time.perf_counter()
        sim.solver.step(sim.state_0, sim.state_1, sim.control, sim.contacts, cfg.dt)
        sim.state_0.assign(sim.state_1)
        wp.synchronize_device(device)
        collide += t1 - t0
        solve += time.perf_counter() - t1
    n = max(1, steps)
    return {"worlds": len(q), "collider_faces": len(collider.faces), "collider": sim.collider.name,
            **sim.collider.load(), "collide_ms": round(1e3 * collide / n, 3), "solve_ms": round(1e3 * solve / n, 3)}
