"""Configuration and per-grasp result of the six-axis test (:class:`SixAxisConfig`, :class:`SixAxisResult`).

Defaults: ``configs/validation.yaml`` (``six_axis``); docs/validation.md says why each value is what it is.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
import warp as wp

from adfg_warp.errors import ConfigError
from adfg_warp.validation.colliders import COLLIDERS

AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
"""Push directions of the six phases, in order (+x, −x, +y, −y, +z, −z)."""
AXIS_NAMES = ("+x", "-x", "+y", "-y", "+z", "-z")
SQUEEZE_MODES = ("uniform", "balanced", "contact")
"""Values of ``six_axis.squeeze`` (adfg_warp/validation/squeeze.py)."""
DETERMINISTIC_TRIANGLE_PAIRS = (1 << 20) - 1
"""Newton's limit on triangle pairs per collision pipeline with deterministic contact reduction."""


@dataclass(frozen=True)
class SixAxisConfig:
    """Parameters of the six-axis test (defaults: ``configs/validation.yaml``; docs/validation.md says why)."""

    dt: float = 0.002
    """Physics time step [s]."""
    settle_time: float = 0.3
    """Settle phase: the fingers close and squeeze (``squeeze``), no external force [s]."""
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
    max_settle_displacement: float = 0.01
    """Success also needs the settle phase (closing and squeeze, no force) to move the object's centre of mass less
    than this from its grasp pose [m]: a grasp whose closing shoves the object is not the stored grasp (issue 15)."""
    max_settle_rotation_deg: float = 10.0
    """... and to turn the object less than this [deg]."""
    squeeze: str = "contact"
    """Finger targets of the settle phase (adfg_warp/validation/squeeze.py): ``uniform``, the grasp's angles +
    ``flex_extra`` on every inward-flexion joint; ``contact``, each finger closed until it reaches the object, then
    ``squeeze_press`` beyond; ``balanced``, a per-grasp target whose drive torques press the contacts with normal
    forces that cancel on the object."""
    flex_extra: float = 0.5
    """Added to every inward-flexion joint's target by the ``uniform`` squeeze [rad]."""
    squeeze_force: float = 160.0
    """``balanced``: summed normal force of the driven contacts [N]."""
    squeeze_force_min: float = 1.0
    """``balanced``: smallest normal force of a driven contact [N] (at most ``squeeze_force`` / contacts)."""
    squeeze_max_offset: float = 0.5
    """``balanced``: largest joint target offset from the grasp [rad]; a grasp whose forces need more has all of
    them scaled down together."""
    squeeze_contact_gap: float = 0.003
    """``balanced``: a hand primitive within this of the object surface is a contact [m]."""
    squeeze_press: float = 0.2
    """``contact``: added to every inward-flexion joint of a finger beyond where the finger reaches the object [rad]."""
    squeeze_close_max: float = 0.6
    """``contact``: the farthest a finger is closed (every inward-flexion joint, before the press) looking for the
    object [rad]; a finger that does not reach it within this is closed by this much (+ the press)."""
    squeeze_ramp_time: float = 0.0
    """Closing ramp [s]: the finger targets move linearly from the grasp's angles to the closed ones over this time
    at the start of the settle phase (0: a step to the closed targets at t = 0; at most ``settle_time``)."""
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
    """Contacts per world, at least: the sdf collider raises it (and ``njmax`` in the same ratio) to its 16 rows per
    hand shape where a hand has more shapes than this holds (``colliders.solver_capacity``; LEAP: 71 shapes, 1,136)."""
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
    collider: str = "mesh"
    """Contact model (:data:`~adfg_warp.validation.colliders.COLLIDERS`): ``mesh`` is Newton's collision pipeline,
    the hand's primitives against every triangle of the object's collision mesh."""
    stop_decided: bool = False
    """Skip work on grasps whose verdict is decided (the object beyond ``max_displacement`` or ``max_rotation_deg`` at
    a phase end): the sdf collider stops colliding them, and the simulation ends once all of its grasps are decided.
    Verdicts are unchanged; the displacement and rotation of phases not run are stored as inf (issue 14)."""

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
        """Raise :class:`~adfg_warp.errors.ConfigError` naming the first key whose value is out of range."""
        positive = ("dt", "settle_time", "phase_time", "max_displacement", "max_rotation_deg",
                    "max_settle_displacement", "max_settle_rotation_deg", "object_mass",
                    "link_density", "worlds_per_batch", "worlds_per_batch_cuda", "njmax", "nconmax",
                    "func_sample_every", "triangle_pairs_per_world", "squeeze_force", "squeeze_contact_gap",
                    "squeeze_max_offset", "squeeze_close_max")
        for key in positive:
            if not getattr(self, key) > 0:
                raise ConfigError(f"validation config six_axis.{key} = {getattr(self, key)!r}: must be > 0")
        if not 0.0 <= self.squeeze_ramp_time <= self.settle_time:
            raise ConfigError(f"validation config six_axis.squeeze_ramp_time = {self.squeeze_ramp_time!r}: must be "
                              f"in [0, settle_time = {self.settle_time}]")
        if self.squeeze not in SQUEEZE_MODES:
            raise ConfigError(f"validation config six_axis.squeeze = {self.squeeze!r}: use "
                              f"{' or '.join(SQUEEZE_MODES)}")
        if self.squeeze_press < 0:
            raise ConfigError(f"validation config six_axis.squeeze_press = {self.squeeze_press!r}: must be >= 0")
        if self.squeeze_force_min < 0:
            raise ConfigError(f"validation config six_axis.squeeze_force_min = {self.squeeze_force_min!r}: must be "
                              ">= 0")
        if self.force_frame not in ("object", "world"):
            raise ConfigError(f"validation config six_axis.force_frame = {self.force_frame!r}: use object or world")
        if self.cone not in ("elliptic", "pyramidal"):
            raise ConfigError(f"validation config six_axis.cone = {self.cone!r}: use elliptic or pyramidal")
        if self.collider not in COLLIDERS:
            raise ConfigError(f"validation config six_axis.collider = {self.collider!r}: allowed values are "
                              f"{', '.join(COLLIDERS)}")

    @property
    def settle_steps(self) -> int:
        """Physics steps of the settle phase."""
        return max(1, int(round(self.settle_time / self.dt)))

    @property
    def phase_steps(self) -> int:
        """Physics steps of each force phase."""
        return max(1, int(round(self.phase_time / self.dt)))

    @property
    def test_steps(self) -> int:
        """Physics steps of the whole test of one grasp (settling and the six phases)."""
        return self.settle_steps + len(AXES) * self.phase_steps

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def batch_size(self, device: str) -> int:
        """Worlds per simulation on ``device``. Only the ``mesh`` collider's deterministic triangle-pair budget caps
        it; the ``sdf`` collider stages no triangle pairs (its fixed contact rows are deterministic at any size)."""
        size = self.worlds_per_batch_cuda if wp.get_device(device).is_cuda else self.worlds_per_batch
        if self.deterministic and self.collider == "mesh":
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
    """Held at the end of all six phases and the settle phase within the settle bound, [B] bool (SR)."""
    func_success: np.ndarray
    """``success`` and functional force above threshold, [B] bool (SR_func)."""
    displacement: np.ndarray
    """Centre-of-mass displacement from the settled pose at the end of each phase [m], [B, 6] float32."""
    rotation: np.ndarray
    """Rotation from the settled pose at the end of each phase [rad], [B, 6] float32."""
    func_force: np.ndarray
    """Mean contact force of the functional finger on the functional part during settling [N], [B] float32."""
    failed_phase: np.ndarray
    """Index of the first failed force phase (0..5 in :data:`AXIS_NAMES` order), −1 when held throughout (whatever
    the settle motion), [B] int32."""
    settle_displacement: np.ndarray
    """How far the object's centre of mass moved during settling, from its grasp pose [m], [B] float32."""
    settle_rotation: np.ndarray
    """How far the object turned during settling, from its grasp pose [rad], [B] float32."""
    success_unbounded: np.ndarray
    """Held at the end of all six phases, whatever the settle motion, [B] bool (SR without the settle bound)."""
    contact_overflow: np.ndarray
    """The grasp's simulation dropped contacts at some step (Newton's triangle-pair or contact-reduction buffer was
    full: raise ``triangle_pairs_per_world``), [B] bool."""

    @classmethod
    def empty(cls, count: int) -> SixAxisResult:
        """A result of ``count`` grasps before any simulation: failed, NaN motions."""
        nan1, nan6 = np.full(count, np.nan, np.float32), np.full((count, 6), np.nan, np.float32)
        false = np.zeros(count, dtype=bool)
        return cls(success=false.copy(), func_success=false.copy(), displacement=nan6, rotation=nan6.copy(),
                   func_force=np.zeros(count, np.float32), failed_phase=np.zeros(count, np.int32),
                   settle_displacement=nan1, settle_rotation=nan1.copy(), success_unbounded=false.copy(),
                   contact_overflow=false.copy())

    def as_dict(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def take(self, indices: np.ndarray) -> SixAxisResult:
        """The rows ``indices`` of every array, as a result of ``len(indices)`` grasps."""
        return SixAxisResult(**{k: v[indices] for k, v in self.as_dict().items()})

    def dataset_fields(self) -> dict[str, np.ndarray]:
        """The ``/grasps`` fields the validate command writes (adfg_warp/dataset/schema.py), ``validated`` included."""
        return {"validated": np.ones(len(self.success), dtype=bool), "valid_success": self.success,
                "valid_func_success": self.func_success, "valid_displacement": self.displacement,
                "valid_rotation": self.rotation, "valid_func_force": self.func_force,
                "valid_success_unbounded": self.success_unbounded,
                "valid_failed_phase": self.failed_phase.astype(np.int8),
                "valid_settle_displacement": self.settle_displacement,
                "valid_settle_rotation": self.settle_rotation}
