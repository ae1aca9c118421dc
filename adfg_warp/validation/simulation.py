"""Stepping one six-axis simulation: a Newton model of ``W`` worlds, its solver and collider, the step program
(eager or a captured CUDA graph), and :func:`simulate`, the settle phase and the six force phases of one batch.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
import warp as wp

from adfg_warp.errors import SimulationError
from adfg_warp.rotations import quat_to_matrix
from adfg_warp.usd.convert import HandArrays
from adfg_warp.validation.colliders import make_collider, solver_capacity
from adfg_warp.validation.config import AXES, AXIS_NAMES, SixAxisConfig
from adfg_warp.validation.readout import (
    functional_force,
    grasp_func_force,
    phase_verdicts,
    quat_angle,
    settle_verdict,
)
from adfg_warp.validation.world import (
    ObjectBody,
    ObjectInputs,
    WorldLayout,
    model_shape,
    object_bodies,
    set_grasp_state,
    world_template,
)

CONTACT_DEFAULTS = ("type",)
"""MuJoCo Warp contact fields that Newton's contact conversion never writes and ``mujoco_warp.reset_data`` sets to
other values than a new solver holds (``type``: 1, a constraint, in a new solver; 0 after a reset, which leaves the
contacts out of the solve): :meth:`Simulation.load` puts a new solver's values back."""


def _padded(world_object: np.ndarray, q: np.ndarray, closed: np.ndarray | None, worlds: int):
    """``world_object``, ``q`` and ``closed`` padded to ``worlds`` rows with copies of their last row, and
    ``worlds``."""
    n, W = len(q), int(worlds)
    if W < n or (W and not n):
        raise SimulationError(f"Simulation: {n} grasps for {W} worlds")
    if n == W:
        return world_object, q, closed, W
    pick = np.minimum(np.arange(W), n - 1)
    return world_object[pick], np.asarray(q)[pick], None if closed is None else np.asarray(closed)[pick], W


class Simulation:
    """One Newton model of ``W`` worlds (hand + one object each) with its solver, collider and step programs.

    Worlds are built per object (``ModelBuilder.replicate`` of a hand + object template, one call per object, in
    ``world_object`` order), so every world has the same bodies, joints and shape count and only the object's mesh
    and mass properties differ between worlds. ``worlds`` (at least ``len(q)``) pads the batch with copies of its last
    grasp (:attr:`padding`, never collided); :meth:`load` gives a built simulation other grasps (collider sdf).

    A step is: clear forces, apply the phase's object force, collide, solve, copy the new state into ``state_0``
    (``State.assign`` rather than swapping references, so one captured step can be replayed any number of times).
    On CUDA with ``cuda_graph`` the plain step is captured once and replayed; steps that sample contact forces and
    steps seen by a recorder run eagerly. Eager and replayed steps launch the same kernels on the same buffers.
    ``on_step`` (when set) is called after every step, on the host, without a device sync. ``closed``: the finger
    targets [W, dof] of the settle phase (``squeeze.squeeze_targets``; ``None``: the uniform squeeze).
    """

    def __init__(self, hand: HandArrays, hand_usd, objects: list[ObjectInputs], world_object: np.ndarray,
                 func_links: list[list[int]], q: np.ndarray, cfg: SixAxisConfig, device: str, recorder,
                 closed: np.ndarray | None = None, worlds: int | None = None):
        import newton

        world_object = np.asarray(world_object, dtype=np.int64)
        if len(q) and np.any(np.diff(world_object) < 0):
            raise SimulationError("Simulation: world_object must be sorted (worlds are built per object)")
        self.grasps = len(q)
        """Worlds holding this batch's grasps (the first ones; the others are :attr:`padding`)."""
        world_object, q, closed, W = _padded(world_object, q, closed, len(q) if worlds is None else worlds)
        self.W, self.cfg, self.device, self.recorder = W, cfg, device, recorder
        self.hand = hand
        self.on_step: Callable[[], None] | None = None
        self.func_links = func_links
        builder = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
        world: WorldLayout | None = None
        for o, inputs in enumerate(objects):
            count = int(np.count_nonzero(world_object == o))
            if count == 0:
                continue
            template, this = world_template(hand, hand_usd, inputs.stage, cfg)
            if world is not None and not this.same_shape(world):
                raise SimulationError("Simulation: objects give different world layouts; one rigid body each expected")
            world = world or this
            builder.replicate(template, count)
        self.world = world
        self.shapes = world.shapes
        self.model = model = builder.finalize(device)
        self.control = model.control()
        self.state_0, self.state_1 = model.state(), model.state()
        self._set_grasps(objects, world_object, q, closed)
        self.cfg = cfg = solver_capacity(cfg, model, W)
        self.solver = solver = newton.solvers.SolverMuJoCo(
            model, use_mujoco_contacts=False, solver="newton", integrator="implicitfast", cone=cfg.cone,
            impratio=cfg.impratio, iterations=cfg.solver_iterations, ls_iterations=cfg.ls_iterations,
            njmax=cfg.njmax, nconmax=cfg.nconmax)
        self.collider = make_collider(cfg, model, W, solver)
        contact = solver.mjw_data.contact
        self.contact_defaults = {name: wp.clone(getattr(contact, name)) for name in CONTACT_DEFAULTS}
        """A new solver's MuJoCo Warp contact fields that :meth:`load` restores after ``reset_data``."""
        self.contacts = self.collider.contacts
        self.observables = solver.observables(contacts=self.contacts, kinds={solver.ObservableKind.CONTACT_F})

        self.obj_rows = world.object_body + world.bodies * np.arange(W)  # every world has the same body count
        self.body_f = wp.zeros(model.body_count, dtype=wp.spatial_vector, device=device)
        # Functional finger shapes per world (local shape indices of the template).
        self.finger_shapes = []
        for fl in func_links:
            local = sorted(s for l in fl for s in world.hand.body_shapes.get(int(world.hand.link_body[l]), []))
            self.finger_shapes.append(np.array(local, dtype=np.int64))
        self.obj_shape_set = set(world.object_shapes)
        self.use_graph = wp.get_device(device).is_cuda and cfg.cuda_graph and recorder is None
        self.graph = None
        self.collider.set_decided(self.padding)

    def _set_grasps(self, objects: list[ObjectInputs], world_object: np.ndarray, q: np.ndarray,
                    closed: np.ndarray | None) -> None:
        """The worlds' grasps (``q``, ``closed`` and ``world_object`` padded to ``W``): joint state, targets, the
        closing ramp, both states (world poses by forward kinematics) and the clocks."""
        import newton

        model, cfg = self.model, self.cfg
        self.world_object = world_object
        self.labelers = [o.labeler for o in objects]
        self.com_local = np.stack([o.com_local for o in objects])[world_object]
        set_grasp_state(model, self.control, self.world, self.hand, q, cfg, closed)
        # six_axis.squeeze_ramp_time: targets go linearly from the grasp's angles to the closed ones (issue 15).
        self.ramp = ((model.joint_q.numpy().copy(), self.control.joint_target_q.numpy().copy())  # CPU: numpy() views
                     if cfg.squeeze_ramp_time > 0 else None)
        fresh = model.state()  # what a new model's states hold: joint state from the model, bodies at rest
        self.state_0.assign(fresh)
        self.state_1.assign(fresh)
        newton.eval_fk(model, model.joint_q, model.joint_qd, self.state_0)
        self.sim_time = 0.0
        self.step_count = 0

    @property
    def padding(self) -> np.ndarray:
        """Worlds [W] bool that hold no grasp of this batch (copies of its last grasp, never collided)."""
        return np.arange(self.W) >= self.grasps

    def load(self, objects: list[ObjectInputs], world_object: np.ndarray, q: np.ndarray,
             closed: np.ndarray | None = None, bodies: list[ObjectBody] | None = None, recorder=None) -> None:
        """Hold other grasps (at most ``W``; the rest of the worlds are padding) of other objects, as a new
        simulation of them would, without building one: the model, solver, collider buffers and captured step are
        kept; the objects' mass properties are written in place (``notify_model_changed``), MuJoCo Warp's data is
        reset, the states and targets are set as the constructor sets them and the collider takes the objects'
        meshes. ``collider: sdf`` only: the object's geometry then lives in the collider alone (the mesh collider
        collides the model's own shapes). ``bodies``: the objects' :func:`~adfg_warp.validation.world.object_bodies`
        (made here when not given); ``recorder``: as the constructor's, for these grasps. The results are
        bit-identical to a new simulation's (tests/validation/test_sdf_reuse.py)."""
        import mujoco_warp
        import newton

        if self.collider.name != "sdf":
            raise SimulationError(f"Simulation.load: reusing a simulation needs collider sdf, not "
                                  f"{self.collider.name!r} (the mesh collider collides the model's own meshes)")
        world_object = np.asarray(world_object, dtype=np.int64)
        if not 0 < len(q) <= self.W or world_object.shape != (len(q),):
            raise SimulationError(f"Simulation.load: {len(q)} grasps ({world_object.shape} objects) for a "
                                  f"simulation of {self.W} worlds")
        grasps = len(q)
        world_object, q, closed, _ = _padded(world_object, q, closed, self.W)
        bodies = bodies or object_bodies([o.stage for o in objects], self.cfg, self.device)
        model, solver = self.model, self.solver
        obj_shape = self.world.object_shapes[0]
        built = model_shape(model, obj_shape)
        for o in np.unique(world_object):
            if not np.array_equal(bodies[o].shape, built):
                raise SimulationError("Simulation.load: an object's collision shape frame, scale, margin or gap "
                                      "differs from the built model's; build a new simulation for it")
        self.grasps, self.on_step = grasps, None  # set once the batch is accepted; no stale progress callback
        rows = self.obj_rows
        for name, values in (("body_mass", [b.mass[0] for b in bodies]), ("body_inv_mass", [b.mass[1] for b in bodies]),
                             ("body_inertia", [b.inertia[0] for b in bodies]),
                             ("body_inv_inertia", [b.inertia[1] for b in bodies]),
                             ("body_com", [b.com for b in bodies])):
            array = getattr(model, name)
            host = array.numpy().copy()
            host[rows] = np.asarray(values, dtype=np.float32)[world_object]
            array.assign(host)
        solver.notify_model_changed(newton.ModelFlags.BODY_INERTIAL_PROPERTIES)
        with wp.ScopedDevice(self.device):
            mujoco_warp.reset_data(solver.mjw_model, solver.mjw_data)
        for name, values in self.contact_defaults.items():
            wp.copy(getattr(solver.mjw_data.contact, name), values)
        self._set_grasps(objects, world_object, q, closed)
        self.bodies = bodies  # their device meshes must outlive the steps that query them
        if self.collider.set_objects([b.mesh_id for b in bodies], [b.vertices for b in bodies],
                                     world_object):
            self.graph = None  # the collider's grids moved: capture the step again
        self.collider.set_decided(self.padding)
        if (self.recorder is None) != (recorder is None):  # recorded steps run eagerly
            self.use_graph = wp.get_device(self.device).is_cuda and self.cfg.cuda_graph and recorder is None
        self.recorder = recorder

    def _step(self, sample: bool) -> None:
        """One step; no allocation and no host sync (so it can be captured)."""
        s0, s1 = self.state_0, self.state_1
        s0.clear_forces()
        wp.copy(s0.body_f, self.body_f)
        self.collider.collide(s0)
        self.solver.step(s0, s1, self.control, self.contacts, self.cfg.dt,
                         observables=self.observables if sample else None)
        s0.assign(s1)

    def _plain_step(self) -> None:
        if not self.use_graph:
            self._step(False)
            return
        if self.graph is None:
            self._step(False)  # loads every module the step launches before capturing
            try:
                with wp.ScopedCapture(device=self.device, force_module_load=False) as capture:
                    self._step(False)  # recorded, not run: the warm-up step above is this call's one step
            except Exception as exc:  # a host sync or allocation inside the step: keep going eagerly
                self.use_graph = False
                warnings.warn(f"six-axis test: CUDA graph capture of the Newton step failed ({exc}); stepping "
                              "eagerly (same kernels, slower; set six_axis.cuda_graph=false to skip the attempt)",
                              RuntimeWarning, stacklevel=2)
                return
            self.graph = capture.graph
            return
        wp.capture_launch(self.graph)

    def contacts_dropped(self) -> bool:
        """Whether any step so far dropped contacts (the collider's sticky device flag)."""
        return self.collider.dropped()

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Objects' centres of mass [W, 3] [m] and orientations [W, 4] (xyzw), wrist frame (host sync)."""
        bq = self.state_0.body_q.numpy()[self.obj_rows].astype(np.float64)
        R = quat_to_matrix(bq[:, 3:])
        com = bq[:, :3] + np.einsum("wij,wj->wi", R, self.com_local)
        return com, bq[:, 3:]

    def advance(self, n: int, force: np.ndarray | None, sample_func: bool = False) -> np.ndarray:
        """``n`` steps with ``force [W, 3]`` [N] on the objects' centres of mass (``None``: no force); returns the
        mean functional-finger force [W, F] over the sampled steps (zeros unless ``sample_func``)."""
        cfg, W = self.cfg, self.W
        func_sum = np.zeros((W, max(1, len(self.func_links))), dtype=np.float64)
        samples = 0
        body_f = np.zeros((self.model.body_count, 6), dtype=np.float32)
        if force is not None:
            body_f[self.obj_rows, :3] = force
        self.body_f.assign(body_f)
        for i in range(n):
            if self.ramp is not None:  # closing ramp: this step's targets (host copy, before the step or its graph)
                alpha = min(1.0, (self.step_count + 1) * cfg.dt / cfg.squeeze_ramp_time)
                start, end = self.ramp
                self.control.joint_target_q.assign((start + alpha * (end - start)).astype(np.float32))
                if alpha >= 1.0:
                    self.ramp = None
            sample = sample_func and (i >= n // 2) and (i % cfg.func_sample_every == 0)
            if sample:
                self._step(True)
            else:
                self._plain_step()
            self.sim_time += cfg.dt
            self.step_count += 1
            if sample:
                func_sum += functional_force(self.contacts, self.observables, self.shapes, self.obj_shape_set,
                                             self.finger_shapes, self.labelers, self.world_object, W)
                samples += 1
            if self.recorder is not None and self.step_count % self.recorder.every == 0:
                self.recorder(self.model, self.state_0, self.sim_time)
            if self.on_step is not None:
                self.on_step()
        return func_sum / max(samples, 1)


def simulate(hand: HandArrays, hand_usd, objects: list[ObjectInputs], world_object: np.ndarray,
             func_links: list[list[int]], q: np.ndarray, finger: np.ndarray, cfg: SixAxisConfig, device: str,
             recorder, times=None, progress: Callable[[float, str], None] | None = None,
             closed: np.ndarray | None = None, sim: Simulation | None = None) -> dict[str, np.ndarray]:
    """Simulate ``W = len(q)`` worlds, world ``w`` holding ``objects[world_object[w]]`` (``world_object`` sorted);
    return the per-grasp result arrays (the fields of :class:`~adfg_warp.validation.config.SixAxisResult` but
    ``func_success``). ``progress(grasps, phase)``, when given, is called after every step with the fraction of the
    ``W`` grasps' test that the step completed (``W / cfg.test_steps``) and the phase (``settle`` or an axis name of
    :data:`~adfg_warp.validation.config.AXIS_NAMES`). ``closed``: the worlds' squeeze targets [W, dof]
    (``squeeze.squeeze_targets``; ``None``: the uniform squeeze). ``sim``: a simulation that already holds these
    grasps in its first ``W`` worlds (built, or reused through :meth:`Simulation.load`); ``None``: one is built."""
    from adfg_warp.timing import stage_of

    stage = stage_of(times)
    if sim is None:
        with stage("build"):
            sim = Simulation(hand, hand_usd, objects, world_object, func_links, q, cfg, device, recorder, closed)
    elif sim.grasps != len(q):
        raise SimulationError(f"simulate: the simulation holds {sim.grasps} grasps, not these {len(q)}")
    share = len(q) / cfg.test_steps

    def report(phase: str) -> None:
        if progress is not None:
            sim.on_step = lambda: progress(share, phase)

    report("settle")
    with stage("settle"):
        com_start, quat_start = sim.object_pose()
        func = sim.advance(cfg.settle_steps, None, sample_func=True)
        com0, quat0 = sim.object_pose()
    W, n = sim.W, len(q)
    settle_disp = np.linalg.norm(com0 - com_start, axis=1)
    settle_rot = quat_angle(quat_start, quat0)
    R0 = quat_to_matrix(quat0)
    disp = np.zeros((W, 6))
    rot = np.zeros((W, 6))
    decided = sim.padding  # six_axis.stop_decided: the object is already beyond a threshold (padding: no grasp)
    with stage("push"):
        for k, axis in enumerate(AXES):
            if cfg.stop_decided and decided.all():  # every verdict is known: the other phases are not run
                disp[:, k:] = rot[:, k:] = np.inf
                if progress is not None:
                    progress(share * cfg.phase_steps * (len(AXES) - k), AXIS_NAMES[k])
                break
            report(AXIS_NAMES[k])
            if cfg.force_frame == "object":
                force = cfg.force * np.einsum("wij,j->wi", R0, axis)
            else:
                force = np.tile(cfg.force * axis, (W, 1))
            sim.advance(cfg.phase_steps, force.astype(np.float32))
            com, quat = sim.object_pose()
            disp[:, k] = np.linalg.norm(com - com0, axis=1)
            rot[:, k] = quat_angle(quat0, quat)
            if cfg.stop_decided:
                decided |= ~((disp[:, k] < cfg.max_displacement) & (rot[:, k] < np.deg2rad(cfg.max_rotation_deg)))
                sim.collider.set_decided(decided)
    settle_disp, settle_rot, disp, rot, func = settle_disp[:n], settle_rot[:n], disp[:n], rot[:n], func[:n]
    held, failed, disp, rot = phase_verdicts(disp, rot, cfg)
    func_force = grasp_func_force(func, finger, len(func_links))
    return {"success": held & settle_verdict(settle_disp, settle_rot, cfg), "success_unbounded": held,
            "displacement": disp.astype(np.float32), "rotation": rot.astype(np.float32),
            "func_force": func_force.astype(np.float32), "failed_phase": failed,
            "settle_displacement": settle_disp.astype(np.float32), "settle_rotation": settle_rot.astype(np.float32),
            "contact_overflow": np.full(W, sim.contacts_dropped(), dtype=bool)[:n]}
