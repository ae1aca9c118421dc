"""Building the worlds of the six-axis test: the hand's USD stage, each object's inputs (USD body, collision mesh,
centre of mass, functional-part labeller), the one-world template and each world's initial state and targets.

A world is the hand (our USD articulation, wrist fixed at the world origin, finger drives from the config) and one
free object body placed at the inverse of the grasp's wrist pose (docs/conventions.md: the wrist pose is given in
the object frame).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from adfg_warp.errors import ConfigError, SimulationError
from adfg_warp.hands import layout
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.rotations import matrix_to_quat, rot6d_to_matrix
from adfg_warp.usd.convert import HandArrays, HandUsdOptions, object_mass_properties, write_hand_usd, write_object_usd
from adfg_warp.usd.newton_io import add_hand_usd, add_object_usd
from adfg_warp.validation.config import SixAxisConfig
from adfg_warp.validation.readout import FaceLabeler
from adfg_warp.validation.squeeze import uniform_targets


def object_pose_in_wrist(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Object canonical frame in the wrist frame for grasp rows ``q [..., 9 + dof]``: ``(p [..., 3], quat xyzw
    [..., 4])`` (inverse of the wrist pose, which is given in the object frame), vectorised. The ``scalar``
    arithmetic of :mod:`adfg_warp.rotations` and a batched ``matmul`` are the ones the stored validation results were
    made with (one row at a time before; a batch gives each row's bits)."""
    R = rot6d_to_matrix(layout.rotation6d(q), arithmetic="scalar")
    p = layout.translation(q).astype(np.float64)
    Rt = np.swapaxes(R, -1, -2)
    return -np.matmul(Rt, p[..., None])[..., 0], matrix_to_quat(Rt, arithmetic="scalar")


def hand_stage(hand: HandArrays, cfg: SixAxisConfig):
    """The hand's USD stage with the drives and link masses of ``cfg``."""
    return write_hand_usd(hand, options=HandUsdOptions(
        density=cfg.link_density, drive_stiffness=cfg.joint_ke, drive_damping=cfg.joint_kd,
        drive_max_force=cfg.joint_effort_limit, armature=cfg.armature))


def functional_links(spec, hand: HandArrays) -> list[list[int]]:
    """Per functional finger, the link indices its functional anchors sit on."""
    out = []
    for finger in getattr(spec, "functional", ()):
        names = sorted({p.link for p in finger.anchors})
        out.append([hand.link_names.index(n) for n in names])
    return out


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
                          f"fast-simplification package ({exc}); pip install fast-simplification, or set it "
                          "to 0") from None
    labels = None
    if asset.face_labels is not None:
        centres = np.asarray(asset.vertices, np.float64)[np.asarray(asset.faces)].mean(axis=1)
        _, nearest = cKDTree(centres).query(np.asarray(small.triangles_center))
        labels = np.asarray(asset.face_labels)[nearest].astype(np.int8)
    return ObjectAsset(name=asset.name, category=asset.category, vertices=np.asarray(small.vertices),
                       faces=np.asarray(small.faces, np.int64), face_labels=labels, source=asset.source,
                       seed=asset.seed, meta=dict(asset.meta))


class ObjectInputs(NamedTuple):
    """What a simulation needs of one object."""

    stage: object
    """Its USD body (``pxr.Usd.Stage``): full-mesh mass properties, collider per ``collider_max_faces``."""
    com_local: np.ndarray
    """Centre of mass in the canonical frame [m], [3] (from the full mesh)."""
    labeler: FaceLabeler
    """Is a contact point on the functional part (from the full mesh)."""


def object_inputs(asset: ObjectAsset, cfg: SixAxisConfig, collider: ObjectAsset | None = None) -> ObjectInputs:
    """One object's :class:`ObjectInputs`; its collision mesh is ``collider`` when given, else ``asset`` decimated
    per ``cfg.collider_max_faces``."""
    if collider is None:
        collider = collision_asset(asset, cfg.collider_max_faces)
    stage = write_object_usd(asset, mass=cfg.object_mass, collider=collider)
    com_local = object_mass_properties(asset.vertices, asset.faces, cfg.object_mass).com
    return ObjectInputs(stage, com_local, FaceLabeler(asset, cfg.func_contact_radius))


@dataclass(frozen=True)
class WorldLayout:
    """Where things sit in one world of the model (every world of a simulation has the same layout)."""

    hand: object
    """The hand's body, shape and coordinate indices in the world (``add_hand_usd``'s index)."""
    object_body: int
    """The object's body index in the world."""
    object_shapes: tuple[int, ...]
    """The object's shape indices in the world."""
    object_coord: int
    """First joint coordinate of the object's free joint (position [3], then quaternion xyzw [4])."""
    coords: int
    """Joint coordinates per world."""
    bodies: int
    """Bodies per world."""
    shapes: int
    """Shapes per world."""

    def same_shape(self, other: WorldLayout) -> bool:
        """Same object body, shapes and counts (what replicated worlds of different objects must share)."""
        return (self.object_body, self.object_shapes, self.object_coord, self.coords, self.bodies, self.shapes) == (
            other.object_body, other.object_shapes, other.object_coord, other.coords, other.bodies, other.shapes)


def _builder(cfg: SixAxisConfig):
    """An empty Newton builder with the test's shape defaults (friction, contact gap) and MuJoCo attributes."""
    import newton

    builder = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
    newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
    builder.default_shape_cfg.mu = cfg.friction
    builder.default_shape_cfg.gap = cfg.contact_gap
    return builder


class ObjectBody(NamedTuple):
    """One object's rigid body as a simulation's model holds it (from a model of free bodies that Newton builds
    from the objects' USD the way it builds each world's object), to swap it into a built simulation
    (:meth:`~adfg_warp.validation.simulation.Simulation.load`)."""

    mass: np.ndarray
    """``body_mass``, ``body_inv_mass`` [2] float32 (after Newton's inertia checks)."""
    inertia: np.ndarray
    """``body_inertia``, ``body_inv_inertia`` [2, 3, 3] float32."""
    com: np.ndarray
    """``body_com`` [3] float32 (body frame)."""
    shape: np.ndarray
    """The collision shape's ``shape_transform`` [7], ``shape_scale`` [3], ``shape_margin`` and ``shape_gap``,
    concatenated (float32): what must match the built model's object shape."""
    mesh_id: int
    """The collision mesh's ``wp.Mesh`` on the device (the model's ``shape_source_ptr``)."""
    vertices: np.ndarray
    """The collision mesh's vertices [V, 3] (object frame)."""
    model: object
    """The ``newton.Model`` it was read from (kept: it owns the device mesh)."""


def object_bodies(object_usds, cfg: SixAxisConfig, device: str) -> list[ObjectBody]:
    """The :class:`ObjectBody` of each object USD stage (``ObjectInputs.stage``) on ``device``, from one model of all
    their bodies (one ``finalize``)."""
    builder = _builder(cfg)
    added = [add_object_usd(builder, stage) for stage in object_usds]
    if any(len(shapes) != 1 for _, shapes in added):
        raise SimulationError("an object USD has several collision shapes; a reused simulation needs exactly one")
    model = builder.finalize(device)
    ptr = model.shape_source_ptr.numpy()  # Newton finalizes a mesh once however many shapes hold an equal one
    mass, inv_mass = model.body_mass.numpy(), model.body_inv_mass.numpy()
    inertia, inv_inertia, com = model.body_inertia.numpy(), model.body_inv_inertia.numpy(), model.body_com.numpy()
    return [ObjectBody(mass=np.array([mass[b], inv_mass[b]], np.float32),
                       inertia=np.stack([inertia[b], inv_inertia[b]]).astype(np.float32),
                       com=com[b].astype(np.float32), shape=model_shape(model, shapes[0]),
                       mesh_id=int(ptr[shapes[0]]), vertices=np.asarray(model.shape_source[shapes[0]].vertices),
                       model=model) for b, shapes in added]


def model_shape(model, shape: int) -> np.ndarray:
    """:attr:`ObjectBody.shape` of shape index ``shape`` of ``model``."""
    return np.concatenate([model.shape_transform.numpy()[shape], model.shape_scale.numpy()[shape],
                           [model.shape_margin.numpy()[shape], model.shape_gap.numpy()[shape]]]).astype(np.float32)


def world_template(hand: HandArrays, hand_usd, object_usd, cfg: SixAxisConfig):
    """One world: the hand (drives set from ``cfg``) and the free object; returns ``(builder, WorldLayout)``."""
    import newton

    template = _builder(cfg)
    index = add_hand_usd(template, hand_usd, hand)
    obj_body, obj_shapes = add_object_usd(template, object_usd)
    mode = int(newton.JointTargetMode.POSITION)
    for d in range(hand.dof_count):
        k = int(index.dof_qd[d])
        template.joint_target_ke[k] = cfg.joint_ke
        template.joint_target_kd[k] = cfg.joint_kd
        template.joint_target_mode[k] = mode
        template.joint_effort_limit[k] = cfg.joint_effort_limit
        template.joint_armature[k] = cfg.armature
    obj_joint = next(j for j in range(template.joint_count) if template.joint_child[j] == obj_body)
    world = WorldLayout(index, obj_body, tuple(obj_shapes), template.joint_q_start[obj_joint],
                        template.joint_coord_count, template.body_count, template.shape_count)
    return template, world


def set_grasp_state(model, control, world: WorldLayout, hand: HandArrays, q: np.ndarray, cfg: SixAxisConfig,
                    closed: np.ndarray | None = None) -> None:
    """Start every world ``w`` at grasp ``q[w]`` (object at the inverse wrist pose, joints at the grasp's angles) and
    drive the fingers to ``closed[w]`` (the squeeze's joint targets [W, dof], ``squeeze.squeeze_targets``; ``None``:
    the uniform squeeze, grasp angles + ``flex_extra`` on every inward-flexion joint, clamped to the limits)."""
    W, coords, index, obj_coord = len(q), world.coords, world.hand, world.object_coord
    joint_q = model.joint_q.numpy().reshape(W, coords)
    target = model.joint_target_q.numpy().reshape(W, coords) if hasattr(model, "joint_target_q") else None
    dof_q = layout.joints(q).astype(np.float64)
    if closed is None:
        closed = uniform_targets(q, hand.flexion_dof, hand.joint_lower, hand.joint_upper, cfg.flex_extra)
    joint_q[:, index.dof_coord] = dof_q
    joint_q[:, obj_coord:obj_coord + 3], joint_q[:, obj_coord + 3:obj_coord + 7] = object_pose_in_wrist(q)
    model.joint_q.assign(joint_q.reshape(-1).astype(np.float32))
    ctrl_target = control.joint_target_q.numpy().reshape(W, coords)
    ctrl_target[:, :] = joint_q
    ctrl_target[:, index.dof_coord] = closed
    control.joint_target_q.assign(ctrl_target.reshape(-1).astype(np.float32))
    if target is not None:
        model.joint_target_q.assign(ctrl_target.reshape(-1).astype(np.float32))
