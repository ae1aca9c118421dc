"""The six-axis force test in Newton: does a grasp hold a 1 kg object against 10 N pushes along ±x, ±y, ±z?

One Newton world per grasp (``ModelBuilder.replicate``), zero gravity. Every world holds the hand (from our USD
articulation, wrist fixed at the world origin) and the grasp's object (from our object USD: one free 1 kg body whose
collider is the triangle mesh, placed at the inverse of the grasp's wrist pose). Finger joints are PD-driven to the
grasp's angles plus ``flex_extra`` rad on every inward-flexion joint (signs from the hand spec, clamped to limits).
After a settle phase the object receives ``force`` N along each of the six axes in turn (one phase each). A grasp
succeeds when, at the end of every phase, the object's centre of mass is within ``max_displacement`` of its settled
position and its orientation within ``max_rotation_deg``. SR_func additionally needs the functional finger's contact
force on the object's functional part, averaged over the second half of the settle phase, above
``func_force_threshold``. Physics: SolverMuJoCo on mujoco_warp (the same code path on CPU and CUDA), contacts from
Newton's collision pipeline (primitives against the object's triangles, so concave parts stay concave).

Grasps are sorted by object and chunked into batches (``worlds_per_batch`` on the CPU, ``worlds_per_batch_cuda`` on
CUDA, at most what the deterministic triangle-pair budget allows); one batch is one simulation, whose worlds may hold
different objects. Worlds never interact, so a grasp's result does not depend on its batch companions.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
import warp as wp

from adfg_warp.errors import ConfigError, SimulationError
from adfg_warp.kernels.contacts import note_contact_overflow_kernel
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.usd.convert import (
    HandArrays,
    HandUsdOptions,
    hand_arrays_from_spec,
    matrix_to_quat,
    object_mass_properties,
    quat_to_matrix,
    write_hand_usd,
    write_object_usd,
)
from adfg_warp.usd.newton_io import add_hand_usd, add_object_usd

AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
"""Push directions of the six phases, in order (+x, −x, +y, −y, +z, −z)."""
AXIS_NAMES = ("+x", "-x", "+y", "-y", "+z", "-z")
DETERMINISTIC_TRIANGLE_PAIRS = (1 << 20) - 1
"""Newton's limit on triangle pairs per collision pipeline with deterministic contact reduction."""


@dataclass(frozen=True)
class SixAxisConfig:
    """Parameters of the six-axis test (defaults: ``configs/validation.yaml``; docs/validation.md says why)."""

    dt: float = 0.002
    """Physics time step [s]."""
    settle_time: float = 0.3
    """Settle phase: the fingers close by ``flex_extra`` and squeeze, no external force [s]."""
    phase_time: float = 0.15
    """Duration of each of the six force phases [s] (0.3 gave the same verdicts on 111 grasps, docs/validation.md)."""
    force: float = 10.0
    """External force on the object's centre of mass in each phase [N]."""
    force_frame: str = "object"
    """``object``: the six axes are the object's canonical axes at the settled pose; ``world``: the wrist frame."""
    max_displacement: float = 0.02
    """Success threshold on the centre-of-mass displacement from the settled pose [m]."""
    max_rotation_deg: float = 15.0
    """Success threshold on the rotation from the settled pose [deg]."""
    flex_extra: float = 0.5
    """Added to every inward-flexion joint's target [rad]."""
    joint_ke: float = 5.0
    """Finger PD stiffness [N·m/rad]."""
    joint_kd: float = 0.1
    """Finger PD damping [N·m·s/rad]."""
    joint_effort_limit: float = 10.0
    """Finger torque limit [N·m]."""
    armature: float = 0.001
    """Joint armature [kg m²]."""
    link_density: float = 1000.0
    """Hand link density for the link masses [kg/m³]."""
    object_mass: float = 1.0
    """Object mass [kg]."""
    friction: float = 1.0
    """Coulomb friction coefficient of every contact."""
    contact_gap: float = 0.002
    """Contact detection gap [m] (Newton's default 0.1 m creates many idle contacts; 5 mm gave bit-identical results
    on 111 grasps with 1.9× the triangle pairs, docs/validation.md)."""
    solver_iterations: int = 20
    ls_iterations: int = 30
    cone: str = "elliptic"
    impratio: float = 10.0
    njmax: int = 1600
    """Constraint rows per world (must not overflow: overflowing worlds would drop contacts)."""
    nconmax: int = 400
    """Contacts per world."""
    func_force_threshold: float = 0.5
    """SR_func: functional finger force on the functional part must exceed this [N]."""
    func_contact_radius: float = 0.003
    """A finger contact counts as on the functional part when a functional surface sample is this close [m]."""
    func_sample_every: int = 5
    """Sample contact forces every N steps of the second half of the settle phase."""
    collider_max_faces: int = 0
    """Object collision mesh: decimated (quadric, fast-simplification through trimesh) to at most this many faces;
    0 keeps the mesh. Mass properties and the functional-part labels always come from the full mesh."""
    triangle_pairs_per_world: int = 16384
    """Narrow-phase triangle-pair budget per world (Newton's ``max_triangle_pairs`` = this × worlds); contacts beyond
    it are dropped, with a warning. ``contact_probe`` measures it: ~800 for a Shadow hand on a 2,000-face collider,
    7,000–17,000 on 11–14k-face meshes."""
    deterministic: bool = True
    """Deterministic contact order: bit-identical results whatever the batch. Newton then holds at most 2^20 − 1
    triangle pairs per simulation, so a simulation takes at most (2^20 − 1) // ``triangle_pairs_per_world`` worlds."""
    worlds_per_batch: int = 16
    """Maximum worlds in one simulation on the CPU (results do not depend on it)."""
    worlds_per_batch_cuda: int = 2048
    """The same on a CUDA device (memory bound: ~nconmax·W contacts and njmax·W constraint rows)."""
    cuda_graph: bool = True
    """On CUDA, replay each simulation step (collide + solve) as a captured CUDA graph."""

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> SixAxisConfig:
        """Build from the ``six_axis`` mapping of ``configs/validation.yaml``; unknown keys raise ConfigError."""
        data = dict(data or {})
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ConfigError(f"validation config six_axis: unknown key(s) {unknown}; known: {sorted(known)}")
        out = {}
        for key, value in data.items():
            default = getattr(cls, key)
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise ConfigError(f"validation config six_axis.{key}: expected true or false, got {value!r}")
                out[key] = value
                continue
            try:
                out[key] = type(default)(value)
            except (TypeError, ValueError):
                raise ConfigError(f"validation config six_axis.{key}: expected {type(default).__name__}, "
                                  f"got {value!r}") from None
        cfg = cls(**out)
        cfg.check()
        return cfg

    def check(self) -> None:
        positive = ("dt", "settle_time", "phase_time", "max_displacement", "max_rotation_deg", "object_mass",
                    "link_density", "worlds_per_batch", "worlds_per_batch_cuda", "njmax", "nconmax",
                    "func_sample_every", "triangle_pairs_per_world")
        for key in positive:
            if not getattr(self, key) > 0:
                raise ConfigError(f"validation config six_axis.{key} = {getattr(self, key)!r}: must be > 0")
        if self.force_frame not in ("object", "world"):
            raise ConfigError(f"validation config six_axis.force_frame = {self.force_frame!r}: use object or world")
        if self.cone not in ("elliptic", "pyramidal"):
            raise ConfigError(f"validation config six_axis.cone = {self.cone!r}: use elliptic or pyramidal")

    @property
    def settle_steps(self) -> int:
        return max(1, int(round(self.settle_time / self.dt)))

    @property
    def phase_steps(self) -> int:
        return max(1, int(round(self.phase_time / self.dt)))

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def batch_size(self, device: str) -> int:
        """Worlds per simulation on ``device``."""
        size = self.worlds_per_batch_cuda if wp.get_device(device).is_cuda else self.worlds_per_batch
        if self.deterministic:
            size = min(size, max(1, DETERMINISTIC_TRIANGLE_PAIRS // self.triangle_pairs_per_world))
        return size

    def triangle_pairs(self, worlds: int) -> int:
        """``max_triangle_pairs`` of a simulation of ``worlds`` worlds."""
        pairs = self.triangle_pairs_per_world * max(1, worlds)
        return min(pairs, DETERMINISTIC_TRIANGLE_PAIRS) if self.deterministic else pairs


@dataclass
class SixAxisResult:
    """Per-grasp outcome of :func:`validate_grasps` (all arrays have leading dimension ``grasp_count``)."""

    success: np.ndarray
    """Held at the end of all six phases, [B] bool (SR)."""
    func_success: np.ndarray
    """``success`` and functional force above threshold, [B] bool (SR_func)."""
    displacement: np.ndarray
    """Centre-of-mass displacement from the settled pose at the end of each phase [m], [B, 6] float32."""
    rotation: np.ndarray
    """Rotation from the settled pose at the end of each phase [rad], [B, 6] float32."""
    func_force: np.ndarray
    """Mean contact force of the functional finger on the functional part during settling [N], [B] float32."""
    failed_phase: np.ndarray
    """Index of the first failed phase (0..5 in :data:`AXIS_NAMES` order), −1 when held throughout, [B] int32."""
    settle_displacement: np.ndarray
    """How far the object moved during settling, from its grasp pose [m], [B] float32."""
    contact_overflow: np.ndarray
    """The grasp's simulation dropped contacts at some step (Newton's triangle-pair or contact-reduction buffer was
    full: raise ``triangle_pairs_per_world``), [B] bool."""

    def as_dict(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in ("success", "func_success", "displacement", "rotation", "func_force",
                                              "failed_phase", "settle_displacement", "contact_overflow")}

    def take(self, indices: np.ndarray) -> SixAxisResult:
        """The rows ``indices`` of every array, as a result of ``len(indices)`` grasps."""
        return SixAxisResult(**{k: v[indices] for k, v in self.as_dict().items()})


# ----------------------------------------------------------------------------------------------------------------

def _rot6d_to_matrix(r6: np.ndarray) -> np.ndarray:
    a, b = r6[:3].astype(np.float64), r6[3:6].astype(np.float64)
    e1 = a / np.linalg.norm(a)
    b = b - np.dot(e1, b) * e1
    e2 = b / np.linalg.norm(b)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=1)


def object_pose_in_wrist(q_row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Object canonical frame in the wrist frame for one grasp row: ``(p [3], quat xyzw [4])`` (inverse of the
    wrist pose ``q[0:9]``, which is given in the object frame)."""
    R = _rot6d_to_matrix(q_row[3:9])
    p = q_row[:3].astype(np.float64)
    Rt = R.T
    return -(Rt @ p), matrix_to_quat(Rt)


def _quat_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle between quaternion arrays [..., 4] (float64, robust near 0)."""
    a = a.astype(np.float64)
    b = b.astype(np.float64)
    # relative rotation r = a^-1 b; angle = 2 atan2(|r.xyz|, |r.w|)
    ax, ay, az, aw = -a[..., 0], -a[..., 1], -a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    rx = aw * bx + ax * bw + ay * bz - az * by
    ry = aw * by - ax * bz + ay * bw + az * bx
    rz = aw * bz + ax * by - ay * bx + az * bw
    rw = aw * bw - ax * bx - ay * by - az * bz
    return 2.0 * np.arctan2(np.sqrt(rx * rx + ry * ry + rz * rz), np.abs(rw))


class _FaceLabeler:
    """Is a contact point (object frame) on the object's functional part? Answered with a KD-tree over a dense
    sampling of the functional faces (spacing ≈ ``radius`` / 2, plus their vertices), so that contacts on an edge
    between parts count when they touch the functional side."""

    def __init__(self, asset: ObjectAsset, radius: float, seed: int = 0, max_samples: int = 200_000):
        from scipy.spatial import cKDTree

        v = np.asarray(asset.vertices, dtype=np.float64)
        f = np.asarray(asset.faces, dtype=np.int64)
        labels = (np.zeros(len(f), dtype=np.int32) if asset.face_labels is None
                  else np.asarray(asset.face_labels, dtype=np.int32))
        func = f[labels == PartLabel.FUNCTIONAL]
        self.has_functional = len(func) > 0
        self.radius = radius
        if not self.has_functional:
            return
        tri = v[func]
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        count = int(np.clip(area.sum() / (0.5 * radius) ** 2, 1, max_samples))
        rng = np.random.default_rng(seed)
        pick = rng.choice(len(func), size=count, p=area / area.sum()) if area.sum() > 0 else np.zeros(0, int)
        w = rng.dirichlet(np.ones(3), size=len(pick))
        pts = np.einsum("nk,nkd->nd", w, tri[pick])
        self.tree = cKDTree(np.concatenate([pts, v[np.unique(func)], tri.mean(axis=1)]))

    def near_functional(self, points: np.ndarray) -> np.ndarray:
        """True where the functional surface is within ``radius`` [m] of a point, [N] bool."""
        if not self.has_functional or len(points) == 0:
            return np.zeros(len(points), dtype=bool)
        dist, _ = self.tree.query(points)
        return dist < self.radius


def collision_asset(asset: ObjectAsset, max_faces: int) -> ObjectAsset | None:
    """A copy of ``asset`` decimated to at most ``max_faces`` faces (quadric error metric), face labels carried over
    from the nearest original face; ``None`` when the mesh is already small enough or ``max_faces`` is 0."""
    if max_faces <= 0 or len(asset.faces) <= max_faces:
        return None
    import trimesh
    from scipy.spatial import cKDTree

    mesh = trimesh.Trimesh(np.asarray(asset.vertices, np.float64), np.asarray(asset.faces, np.int64), process=False)
    try:
        small = mesh.simplify_quadric_decimation(face_count=int(max_faces))
    except (ImportError, ModuleNotFoundError) as exc:
        raise ConfigError(f"validation config six_axis.collider_max_faces = {max_faces}: decimation needs the "
                          f"fast-simplification package ({exc}); pip install fast-simplification, or set it to 0") from None
    labels = None
    if asset.face_labels is not None:
        centres = np.asarray(asset.vertices, np.float64)[np.asarray(asset.faces)].mean(axis=1)
        _, nearest = cKDTree(centres).query(np.asarray(small.triangles_center))
        labels = np.asarray(asset.face_labels)[nearest].astype(np.int8)
    return ObjectAsset(name=asset.name, category=asset.category, vertices=np.asarray(small.vertices),
                       faces=np.asarray(small.faces, np.int64), face_labels=labels, source=asset.source,
                       seed=asset.seed, meta=dict(asset.meta))


def _functional_links(spec, hand: HandArrays) -> list[list[int]]:
    """Per functional finger, the link indices its functional anchors sit on."""
    out = []
    for finger in getattr(spec, "functional", ()):
        names = sorted({p.link for p in finger.anchors})
        out.append([hand.link_names.index(n) for n in names])
    return out


# ----------------------------------------------------------------------------------------------------------------

def validate_grasps(hand_spec, assets: Sequence[ObjectAsset], grasps_q: np.ndarray, grasp_object: np.ndarray,
                    config: SixAxisConfig | dict | None = None, device: str = "cpu", *,
                    grasp_finger: np.ndarray | None = None, recorder=None, on_batch=None,
                    times=None) -> SixAxisResult:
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

    Returns:
        :class:`SixAxisResult`.
    """
    cfg = config if isinstance(config, SixAxisConfig) else SixAxisConfig.from_dict(config)
    cfg.check()
    hand = hand_arrays_from_spec(hand_spec)
    q = np.asarray(grasps_q, dtype=np.float32)
    obj = np.asarray(grasp_object, dtype=np.int64).reshape(-1)
    B = q.shape[0] if q.ndim == 2 else -1
    if q.ndim != 2 or q.shape[1] != 9 + hand.dof_count:
        raise SimulationError(f"grasps q has shape {q.shape}; hand {hand.name!r} needs [B, {9 + hand.dof_count}]")
    if obj.shape != (B,):
        raise SimulationError(f"grasp_object has shape {obj.shape}; expected [{B}] (one object index per grasp)")
    if B and (obj.min() < 0 or obj.max() >= len(assets)):
        raise SimulationError(f"grasp_object indexes objects outside 0..{len(assets) - 1}")
    if not np.all(np.isfinite(q)):
        raise SimulationError("grasps q contains NaN or inf; drop those rows before validation")
    finger = np.full(B, -1, dtype=np.int64) if grasp_finger is None else np.asarray(grasp_finger, np.int64)
    if finger.shape != (B,):
        raise SimulationError(f"grasp_finger has shape {finger.shape}; expected [{B}]")

    result = SixAxisResult(
        success=np.zeros(B, dtype=bool), func_success=np.zeros(B, dtype=bool),
        displacement=np.full((B, 6), np.nan, dtype=np.float32), rotation=np.full((B, 6), np.nan, dtype=np.float32),
        func_force=np.zeros(B, dtype=np.float32), failed_phase=np.zeros(B, dtype=np.int32),
        settle_displacement=np.full(B, np.nan, dtype=np.float32), contact_overflow=np.zeros(B, dtype=bool))
    if B == 0:
        return result
    hand_stage = _hand_stage(hand, cfg)
    func_links = _functional_links(hand_spec, hand)
    inputs: dict[int, tuple] = {}
    for k, chunk in enumerate(simulation_batches(obj, cfg, device)):
        used = np.unique(obj[chunk])
        for o in list(inputs):
            if o < used[0]:
                del inputs[o]  # batches follow object order: never needed again
        for o in used:
            if o not in inputs:
                inputs[o] = _object_inputs(assets[o], cfg)
        out = _simulate(hand, hand_stage, [inputs[o] for o in used], np.searchsorted(used, obj[chunk]), func_links,
                        q[chunk], finger[chunk], cfg, device, recorder if k == 0 else None, times)
        for key, value in out.items():
            getattr(result, key)[chunk] = value
        result.func_success[chunk] = result.success[chunk] & (result.func_force[chunk] > cfg.func_force_threshold)
        if on_batch is not None:
            on_batch(chunk, result)
    return result


def simulation_batches(grasp_object: np.ndarray, config: SixAxisConfig, device: str) -> list[np.ndarray]:
    """How :func:`validate_grasps` splits grasps into simulations: indices sorted by object (stable), chunked into
    ``config.batch_size(device)``. One simulation per chunk; its worlds may hold different objects (same bodies and
    joints, per-world collision meshes and mass properties)."""
    order = np.argsort(np.asarray(grasp_object), kind="stable")
    size = config.batch_size(device)
    return [order[start:start + size] for start in range(0, len(order), size)]


def _hand_stage(hand: HandArrays, cfg: SixAxisConfig):
    return write_hand_usd(hand, options=HandUsdOptions(
        density=cfg.link_density, drive_stiffness=cfg.joint_ke, drive_damping=cfg.joint_kd,
        drive_max_force=cfg.joint_effort_limit, armature=cfg.armature))


def _object_inputs(asset: ObjectAsset, cfg: SixAxisConfig, collider: ObjectAsset | None = None) -> tuple:
    """``(object_stage, com_local, labeler)`` of one object: its USD body (collider per ``collider_max_faces`` unless
    given), its centre of mass in the canonical frame and its functional-part labeler (both from the full mesh)."""
    if collider is None:
        collider = collision_asset(asset, cfg.collider_max_faces)
    stage = write_object_usd(asset, mass=cfg.object_mass, collider=collider)
    com_local = object_mass_properties(asset.vertices, asset.faces, cfg.object_mass).com
    return stage, com_local, _FaceLabeler(asset, cfg.func_contact_radius)


def contact_probe(hand_spec, asset: ObjectAsset, grasps_q: np.ndarray, config: SixAxisConfig | dict | None = None,
                  device: str = "cpu", steps: int = 5) -> dict[str, float]:
    """Collision and solver load of one simulation of ``grasps_q`` (one world each) on ``asset``, for sizing buffers
    and choosing ``collider_max_faces``: after one warm-up step, ``steps`` steps with collide and solve timed apart
    (device synchronised). Returns ``worlds``, ``collider_faces``, ``triangle_pairs`` (narrow-phase pairs of the last
    step; Newton drops pairs beyond ``max_triangle_pairs``), ``max_triangle_pairs``, ``contact_candidates`` and
    ``dropped_candidates`` (mesh contact candidates before reduction, held in a buffer of ``max_triangle_pairs``
    entries; the excess is dropped), ``contacts``, ``collide_ms`` and ``solve_ms`` per step."""
    import time

    cfg = config if isinstance(config, SixAxisConfig) else SixAxisConfig.from_dict(config)
    hand = hand_arrays_from_spec(hand_spec)
    q = np.asarray(grasps_q, dtype=np.float32)
    collider = collision_asset(asset, cfg.collider_max_faces) or asset
    sim = _Simulation(hand, _hand_stage(hand, cfg), [_object_inputs(asset, cfg, collider)], np.zeros(len(q), np.int64),
                      _functional_links(hand_spec, hand), q, cfg, device, None)
    sim._step(False)
    collide = solve = 0.0
    for _ in range(max(1, steps)):
        wp.synchronize_device(device)
        t0 = time.perf_counter()
        sim.pipeline.collide(sim.state_0, sim.contacts)
        wp.synchronize_device(device)
        t1 = time.perf_counter()
        sim.solver.step(sim.state_0, sim.state_1, sim.control, sim.contacts, cfg.dt)
        sim.state_0.assign(sim.state_1)
        wp.synchronize_device(device)
        collide += t1 - t0
        solve += time.perf_counter() - t1
    narrow = sim.pipeline.narrow_phase
    pairs = narrow.triangle_pairs_count
    reducer = getattr(narrow, "global_contact_reducer", None)
    n = max(1, steps)
    return {"worlds": len(q), "collider_faces": len(collider.faces),
            "triangle_pairs": int(pairs.numpy()[0]) if pairs is not None else 0,
            "max_triangle_pairs": int(narrow.max_triangle_pairs),
            "contact_candidates": int(reducer.contact_count.numpy()[0]) if reducer is not None else 0,
            "dropped_candidates": int(reducer.buffer_overflows.numpy()[0]) if reducer is not None else 0,
            "contacts": int(sim.contacts.rigid_contact_count.numpy()[0]),
            "collide_ms": round(1e3 * collide / n, 3), "solve_ms": round(1e3 * solve / n, 3)}


def _world_template(hand: HandArrays, hand_stage, object_stage, cfg: SixAxisConfig):
    """One world: the hand (drives set from ``cfg``) and the free object; returns ``(builder, layout)`` with layout
    ``(hand index, object body, object shapes, object joint's first coordinate, coordinates, bodies, shapes)``."""
    import newton

    template = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
    newton.solvers.SolverMuJoCo.register_custom_attributes(template)
    template.default_shape_cfg.mu = cfg.friction
    template.default_shape_cfg.gap = cfg.contact_gap
    index = add_hand_usd(template, hand_stage, hand)
    obj_body, obj_shapes = add_object_usd(template, object_stage)
    mode = int(newton.JointTargetMode.POSITION)
    for d in range(hand.dof_count):
        k = int(index.dof_qd[d])
        template.joint_target_ke[k] = cfg.joint_ke
        template.joint_target_kd[k] = cfg.joint_kd
        template.joint_target_mode[k] = mode
        template.joint_effort_limit[k] = cfg.joint_effort_limit
        template.joint_armature[k] = cfg.armature
    obj_joint = next(j for j in range(template.joint_count) if template.joint_child[j] == obj_body)
    layout = (index, obj_body, tuple(obj_shapes), template.joint_q_start[obj_joint], template.joint_coord_count,
              template.body_count, template.shape_count)
    return template, layout


def _simulate(hand: HandArrays, hand_stage, objects: list[tuple], world_object: np.ndarray,
              func_links: list[list[int]], q: np.ndarray, finger: np.ndarray, cfg: SixAxisConfig, device: str,
              recorder, times=None) -> dict[str, np.ndarray]:
    """Simulate ``W = len(q)`` worlds, world ``w`` holding ``objects[world_object[w]]`` (``_object_inputs`` tuples;
    ``world_object`` sorted); return the per-grasp result arrays."""
    from adfg_warp.timing import stage_of

    stage = stage_of(times)
    with stage("build"):
        sim = _Simulation(hand, hand_stage, objects, world_object, func_links, q, cfg, device, recorder)
    with stage("settle"):
        com_start, _ = sim.object_pose()
        func = sim.advance(cfg.settle_steps, None, sample_func=True)
        com0, quat0 = sim.object_pose()
    W = len(q)
    settle_disp = np.linalg.norm(com0 - com_start, axis=1)
    R0 = np.stack([quat_to_matrix(r) for r in quat0])
    disp = np.zeros((W, 6))
    rot = np.zeros((W, 6))
    with stage("push"):
        for k, axis in enumerate(AXES):
            if cfg.force_frame == "object":
                force = cfg.force * np.einsum("wij,j->wi", R0, axis)
            else:
                force = np.tile(cfg.force * axis, (W, 1))
            sim.advance(cfg.phase_steps, force.astype(np.float32))
            com, quat = sim.object_pose()
            disp[:, k] = np.linalg.norm(com - com0, axis=1)
            rot[:, k] = _quat_angle(quat0, quat)
    finite = np.isfinite(disp).all(axis=1) & np.isfinite(rot).all(axis=1)
    disp = np.where(np.isfinite(disp), disp, np.inf)
    rot = np.where(np.isfinite(rot), rot, np.inf)
    held = (disp < cfg.max_displacement) & (rot < np.deg2rad(cfg.max_rotation_deg))
    success = held.all(axis=1) & finite
    failed = np.where(success, -1, np.argmin(held, axis=1)).astype(np.int32)
    if len(func_links):
        f = np.where(finger[:, None] >= 0, 0.0, func)
        has = finger >= 0
        f[has, 0] = func[has, np.clip(finger[has], 0, func.shape[1] - 1)]
        func_force = f.max(axis=1)
    else:
        func_force = np.zeros(W)
    return {"success": success, "displacement": disp.astype(np.float32), "rotation": rot.astype(np.float32),
            "func_force": func_force.astype(np.float32), "failed_phase": failed,
            "settle_displacement": settle_disp.astype(np.float32),
            "contact_overflow": np.full(W, sim.contacts_dropped(), dtype=bool)}


class _Simulation:
    """One Newton model of ``W`` worlds (hand + one object each) with its solver, contacts and step programs.

    Worlds are built per object (``ModelBuilder.replicate`` of a hand + object template, one call per object, in
    ``world_object`` order), so every world has the same bodies, joints and shape count and only the object's mesh
    and mass properties differ between worlds.

    A step is: clear forces, apply the phase's object force, collide, solve, copy the new state into ``state_0``
    (``State.assign`` rather than swapping references, so one captured step can be replayed any number of times).
    On CUDA with ``cuda_graph`` the plain step is captured once and replayed; steps that sample contact forces and
    steps seen by a recorder run eagerly. Eager and replayed steps launch the same kernels on the same buffers.
    """

    def __init__(self, hand, hand_stage, objects, world_object, func_links, q, cfg, device, recorder):
        import newton

        W = len(q)
        world_object = np.asarray(world_object, dtype=np.int64)
        if W and np.any(np.diff(world_object) < 0):
            raise SimulationError("_Simulation: world_object must be sorted (worlds are built per object)")
        self.W, self.cfg, self.device, self.recorder = W, cfg, device, recorder
        self.func_links = func_links
        self.world_object = world_object
        self.labelers = [labeler for _, _, labeler in objects]
        self.com_local = np.stack([com for _, com, _ in objects])[world_object]
        builder = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
        layout = None
        for o, (object_stage, _, _) in enumerate(objects):
            count = int(np.count_nonzero(world_object == o))
            if count == 0:
                continue
            template, this = _world_template(hand, hand_stage, object_stage, cfg)
            if layout is not None and this[1:] != layout[1:]:
                raise SimulationError("_Simulation: objects give different world layouts; one rigid body each expected")
            layout = layout or this
            builder.replicate(template, count)
        index, obj_body, obj_shapes, obj_coord, coords, bodies, self.shapes = layout
        self.model = model = builder.finalize(device)

        # Per-world initial state and targets.
        joint_q = model.joint_q.numpy().reshape(W, coords)
        target = model.joint_target_q.numpy().reshape(W, coords) if hasattr(model, "joint_target_q") else None
        dof_q = q[:, 9:].astype(np.float64)
        closed = np.clip(dof_q + cfg.flex_extra * hand.flexion_dof[None, :], hand.joint_lower, hand.joint_upper)
        for w in range(W):
            joint_q[w, index.dof_coord] = dof_q[w]
            p, quat = object_pose_in_wrist(q[w])
            joint_q[w, obj_coord:obj_coord + 3] = p
            joint_q[w, obj_coord + 3:obj_coord + 7] = quat
        model.joint_q.assign(joint_q.reshape(-1).astype(np.float32))
        self.control = model.control()
        ctrl_target = self.control.joint_target_q.numpy().reshape(W, coords)
        ctrl_target[:, :] = joint_q
        for w in range(W):
            ctrl_target[w, index.dof_coord] = closed[w]
        self.control.joint_target_q.assign(ctrl_target.reshape(-1).astype(np.float32))
        if target is not None:
            model.joint_target_q.assign(ctrl_target.reshape(-1).astype(np.float32))

        self.state_0, self.state_1 = model.state(), model.state()
        newton.eval_fk(model, model.joint_q, model.joint_qd, self.state_0)
        self.solver = solver = newton.solvers.SolverMuJoCo(
            model, use_mujoco_contacts=False, solver="newton", integrator="implicitfast", cone=cfg.cone,
            impratio=cfg.impratio, iterations=cfg.solver_iterations, ls_iterations=cfg.ls_iterations,
            njmax=cfg.njmax, nconmax=cfg.nconmax)
        # Room for every contact the solver can take (nconmax per world): the default buffer overflows on mesh
        # objects held by a whole hand, and dropped contacts would change the result.
        self.pipeline = newton.CollisionPipeline(model, deterministic=cfg.deterministic,
                                                 rigid_contact_max=cfg.nconmax * W,
                                                 max_triangle_pairs=cfg.triangle_pairs(W))
        self.contacts = self.pipeline.contacts()
        self.observables = solver.observables(contacts=self.contacts, kinds={solver.ObservableKind.CONTACT_F})

        self.obj_rows = obj_body + bodies * np.arange(W)  # every world has the same body count
        self.body_f = wp.zeros(model.body_count, dtype=wp.spatial_vector, device=device)
        # Functional finger shapes per world (local shape indices of the template).
        self.finger_shapes = []
        for fl in func_links:
            local = sorted(s for l in fl for s in index.body_shapes.get(int(index.link_body[l]), []))
            self.finger_shapes.append(np.array(local, dtype=np.int64))
        self.obj_shape_set = set(obj_shapes)
        self.sim_time = 0.0
        self.step_count = 0
        self.use_graph = wp.get_device(device).is_cuda and cfg.cuda_graph and recorder is None
        self.graph = None
        narrow = self.pipeline.narrow_phase
        reducer = getattr(narrow, "global_contact_reducer", None)
        zero = wp.zeros(1, dtype=wp.int32, device=device)
        pairs = getattr(narrow, "triangle_pairs_count", None)
        self._overflow_inputs = [pairs if pairs is not None else zero, int(getattr(narrow, "max_triangle_pairs", 0)),
                                 reducer.buffer_overflows if reducer is not None else zero]
        self.overflow = wp.zeros(1, dtype=wp.int32, device=device)

    def _step(self, sample: bool) -> None:
        """One step; no allocation and no host sync (so it can be captured)."""
        s0, s1 = self.state_0, self.state_1
        s0.clear_forces()
        wp.copy(s0.body_f, self.body_f)
        self.pipeline.collide(s0, self.contacts)
        wp.launch(note_contact_overflow_kernel, dim=1, inputs=self._overflow_inputs, outputs=[self.overflow],
                  device=self.device)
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
        """Whether any step so far dropped contacts (the sticky device flag of ``note_contact_overflow_kernel``)."""
        return bool(self.overflow.numpy()[0])

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        bq = self.state_0.body_q.numpy()[self.obj_rows].astype(np.float64)
        R = np.stack([quat_to_matrix(r[3:]) for r in bq])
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
            sample = sample_func and (i >= n // 2) and (i % cfg.func_sample_every == 0)
            if sample:
                self._step(True)
            else:
                self._plain_step()
            self.sim_time += cfg.dt
            self.step_count += 1
            if sample:
                func_sum += _functional_force(self.contacts, self.observables, self.shapes, self.obj_shape_set,
                                              self.finger_shapes, self.labelers, self.world_object, W)
                samples += 1
            if self.recorder is not None and self.step_count % self.recorder.every == 0:
                self.recorder(self.model, self.state_0, self.sim_time)
        return func_sum / max(samples, 1)


def _functional_force(contacts, observables, shapes_per_world: int, obj_shapes: set, finger_shapes,
                      labelers: list[_FaceLabeler], world_object: np.ndarray, W: int) -> np.ndarray:
    """Per world and functional finger, the summed contact force magnitude [N] between the finger's shapes and the
    object at contact points on the object's functional part. Returns [W, F]."""
    F = max(1, len(finger_shapes))
    out = np.zeros((W, F))
    if not finger_shapes or not any(lab.has_functional for lab in labelers):
        return out
    # The contact-force observable can hold fewer rows than the contact buffer: read what both have.
    n = min(int(contacts.rigid_contact_count.numpy()[0]), observables.contact_f.shape[0],
            contacts.rigid_contact_shape0.shape[0])
    if n == 0:
        return out
    # Copy only the filled rows to the host (the buffers hold nconmax rows per world).
    s0 = contacts.rigid_contact_shape0[:n].numpy()
    s1 = contacts.rigid_contact_shape1[:n].numpy()
    p0 = contacts.rigid_contact_point0[:n].numpy()
    p1 = contacts.rigid_contact_point1[:n].numpy()
    fvec = observables.contact_f[:n].numpy()[:, :3]
    valid = (s0 >= 0) & (s1 >= 0)
    world = np.where(valid, s0 // shapes_per_world, -1)
    l0, l1 = s0 % shapes_per_world, s1 % shapes_per_world
    is_obj0 = np.isin(l0, list(obj_shapes))
    is_obj1 = np.isin(l1, list(obj_shapes))
    other = np.where(is_obj0, l1, l0)
    obj_point = np.where(is_obj0[:, None], p0, p1)  # contact point in the object body frame
    touching = valid & (is_obj0 ^ is_obj1)
    if not np.any(touching):
        return out
    on_func = np.zeros(n, dtype=bool)
    contact_object = np.where(touching, world_object[np.clip(world, 0, W - 1)], -1)
    for o, labeler in enumerate(labelers):
        sel = touching & (contact_object == o)
        if sel.any():
            on_func[sel] = labeler.near_functional(obj_point[sel].astype(np.float64))
    mag = np.linalg.norm(fvec, axis=1)
    for fi, shapes in enumerate(finger_shapes):
        sel = on_func & np.isin(other, shapes)
        np.add.at(out[:, fi], world[sel], mag[sel])
    return out
