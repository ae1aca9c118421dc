"""``six_axis.collider: sdf``: hand-primitive sample points against each object's signed distance (our own kernels).

The mesh collider stages every (hand shape, object triangle) pair in reach, ~7,000 per world, and hands the solver
hundreds of triangle contacts. This collider tests a fixed set of sample points per hand primitive instead
(:func:`primitive_samples`): far samples are culled with a coarse SDF grid of the object, the rest get the exact
closest point and winding-number sign from the object's mesh BVH (``kernels/sdf_contacts.py``), so a contact's
depth, normal and points are those of the triangle mesh itself and concave parts stay concave. Each primitive keeps
at most ``ROWS_PER_SHAPE`` contacts (always its deepest sample and the extremes of its contact patch), in fixed
rows: deterministic by construction, whatever the batch or the thread order, and no contact buffer can overflow
(solver rows beyond ``njmax`` are flagged). docs/validation.md ("The sdf
collider") has the design and the measured A/B against ``mesh``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import warp as wp

from adfg_warp.errors import ConfigError, SimulationError
from adfg_warp.kernels import sdf as sdf_kernels
from adfg_warp.kernels import sdf_contacts as kern

if TYPE_CHECKING:
    from adfg_warp.validation.config import SixAxisConfig

SAMPLE_SPACING = 0.005
"""Largest distance between neighbouring sample points on a box's faces [m]."""
SEGMENT_SPACING = 0.005
"""Largest distance between neighbouring sample points along a capsule's segment [m] (2 mm with up to 24 rows was
measured in session 6: no better agreement with the mesh test on 400 tuning grasps, docs/validation.md)."""
ROWS_PER_SHAPE = 16
"""Most contact rows of one hand primitive (more active samples are reduced: ``kernels/sdf_contacts.py``). A
:class:`~adfg_warp.validation.simulation.Simulation` first raises ``nconmax`` to this many per hand shape
(``colliders.solver_capacity``); only a collider built directly with a smaller ``nconmax`` gets
``nconmax`` // hand shapes rows each, because the solver must take every row."""
GRID_RES = 32
"""Samples per axis of the coarse culling grid of each object (only culls: distances come from exact queries)."""
STIFFNESS = 1.0
"""Contact stiffness of the sdf rows relative to the model's: MuJoCo's ``solref`` time constant is divided by its
square root, so a contact carrying a given force sinks ``STIFFNESS`` times less, as that many rows at one point would.
The mesh collider gives a touching point one row per triangle around it (fingers sink 2.5–3× less); 4 matches its
settle depths, but not its verdicts better than 1 (session 7, docs/validation.md)."""


def primitive_samples(geo_type: int, scale, spacing: float | None = None,
                      segment_spacing: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sample points of one hand collision primitive in its shape frame and their radii: ``(points [n, 3],
    radius [n])`` [m], float64.

    Newton's shape scale conventions: sphere ``(r, ·, ·)`` → its centre with radius ``r``; capsule ``(r, half_height,
    ·)`` along z → points on the segment ``z ∈ [−h, h]``, spaced at most ``segment_spacing``, radius ``r``; box
    (half extents) → a grid on each face, spaced at most ``spacing`` and including edges and corners, radius 0.
    Defaults: :data:`SAMPLE_SPACING`, :data:`SEGMENT_SPACING`."""
    import newton

    spacing = SAMPLE_SPACING if spacing is None else spacing
    segment_spacing = SEGMENT_SPACING if segment_spacing is None else segment_spacing
    s = np.asarray(scale, dtype=np.float64)
    if geo_type == int(newton.GeoType.SPHERE):
        return np.zeros((1, 3)), np.array([s[0]])
    if geo_type == int(newton.GeoType.CAPSULE):
        n = max(2, int(np.ceil(2.0 * s[1] / segment_spacing)) + 1)
        z = np.linspace(-s[1], s[1], n)
        return np.stack([np.zeros(n), np.zeros(n), z], axis=1), np.full(n, s[0])
    if geo_type == int(newton.GeoType.BOX):
        ticks = [np.linspace(-h, h, max(2, int(np.ceil(2.0 * h / spacing)) + 1)) for h in s]
        faces = []
        for axis in range(3):
            u, v = [ticks[i] for i in range(3) if i != axis]
            uu, vv = np.meshgrid(u, v, indexing="ij")
            for side in (-1.0, 1.0):
                pts = np.zeros((uu.size, 3))
                pts[:, [i for i in range(3) if i != axis]] = np.stack([uu.ravel(), vv.ravel()], axis=1)
                pts[:, axis] = side * s[axis]
                faces.append(pts)
        pts = np.unique(np.concatenate(faces), axis=0)  # edges and corners are shared by two or three faces
        return pts, np.zeros(len(pts))
    raise SimulationError(f"sdf collider: hand collision shape type {geo_type} is not supported (sphere, capsule "
                          "and box are); use six_axis.collider=mesh for this hand")


def world_shapes(model, worlds: int) -> tuple[int, int, np.ndarray]:
    """The layout the sdf collider needs of ``model`` (``worlds`` equal worlds, in order, one mesh shape each):
    shapes per world, the object's mesh shape and the hand shapes paired with it (indices within a world)."""
    import newton

    W = int(worlds)
    if W < 1 or model.shape_count % W:
        raise SimulationError(f"sdf collider: {model.shape_count} shapes do not split into {W} equal worlds")
    spw = model.shape_count // W
    shape_type = model.shape_type.numpy()
    shape_world = model.shape_world.numpy()
    if np.any(shape_world != np.repeat(np.arange(W), spw)):
        raise SimulationError("sdf collider: every shape must belong to one world, worlds in order")
    mesh_local = np.flatnonzero(shape_type[:spw] == int(newton.GeoType.MESH))
    if len(mesh_local) != 1:
        raise SimulationError(f"sdf collider: a world needs exactly one mesh shape (the object), has "
                              f"{len(mesh_local)}")
    obj = int(mesh_local[0])
    pairs = model.shape_contact_pairs.numpy() if model.shape_contact_pairs is not None else np.zeros((0, 2))
    pairs = pairs[(pairs[:, 0] < spw) & (pairs[:, 1] < spw)]
    with_obj = (pairs[:, 0] == obj) | (pairs[:, 1] == obj)
    if np.any(~with_obj):
        raise SimulationError(f"sdf collider: the model pairs hand shapes with each other "
                              f"({int(np.sum(~with_obj))} pairs per world), which this collider does not "
                              "collide; use six_axis.collider=mesh")
    hand_shapes = np.unique(np.where(pairs[:, 0] == obj, pairs[:, 1], pairs[:, 0]))
    return spw, obj, hand_shapes


def contact_rows(model, worlds: int) -> int:
    """Contact rows per world the sdf collider gives ``model``: ``ROWS_PER_SHAPE`` per hand shape paired with the
    object (the solver's ``nconmax`` must hold them all: :func:`~adfg_warp.validation.colliders.solver_capacity`)."""
    return len(world_shapes(model, worlds)[2]) * ROWS_PER_SHAPE


class SdfCollider:
    """The ``sdf`` collider of one simulation (same surface as :class:`~adfg_warp.validation.colliders.MeshCollider`).

    The hand shapes it tests are those Newton pairs with the object shape (``model.shape_contact_pairs``, so
    collision filtering is Newton's); the mesh collider's models have no hand–hand pairs, and a model that does is
    refused rather than simulated without them. Each world holds one mesh-type object shape at the same index."""

    name = "sdf"

    def __init__(self, cfg: SixAxisConfig, model, worlds: int, *, solver=None, spacing: float | None = None,
                 segment_spacing: float | None = None, grid_res: int | None = None,
                 rows_per_shape: int | None = None, stiffness: float | None = None):
        import newton

        self.device = model.device
        grid_res = GRID_RES if grid_res is None else grid_res
        if rows_per_shape is not None and int(rows_per_shape) <= kern.PICKS:
            raise SimulationError(f"sdf collider: rows_per_shape = {rows_per_shape} must exceed {kern.PICKS}")
        W = int(worlds)
        spw, obj, hand_shapes = world_shapes(model, W)
        shape_type = model.shape_type.numpy()
        scale = model.shape_scale.numpy()
        if np.any(np.abs(scale[obj::spw] - 1.0) > 1e-6):
            raise SimulationError("sdf collider: object meshes must have unit shape scale (the object USD authors "
                                  "metres and scale 1)")
        points, radius, counts = [], [], []
        for s in hand_shapes:
            p, r = primitive_samples(int(shape_type[s]), scale[s], spacing, segment_spacing)
            points.append(p)
            radius.append(r)
            counts.append(len(p))
        H = len(hand_shapes)
        S = int(sum(counts))
        fit = cfg.nconmax // max(H, 1)
        self.rows_per_shape = min(ROWS_PER_SHAPE, fit) if rows_per_shape is None else int(rows_per_shape)
        """Contact rows of one hand shape."""
        self.rows_per_world = H * self.rows_per_shape
        """Contact rows of one world: ``rows_per_shape`` per hand shape."""
        if cfg.nconmax < self.rows_per_world or self.rows_per_shape <= kern.PICKS:
            need = H * max(self.rows_per_shape, kern.PICKS + 1)
            raise ConfigError(f"validation config six_axis.nconmax = {cfg.nconmax}: the sdf collider gives every "
                              f"world {self.rows_per_shape} contact rows per hand shape ({H} shapes, at least "
                              f"{kern.PICKS + 1} each) and the solver must take them all; set nconmax >= {need}")
        self.worlds, self.slots, self.shapes_per_world, self.object_shape = W, S, spw, obj
        dev = self.device
        self.hand_shape = wp.array(hand_shapes.astype(np.int32), dtype=int, device=dev)
        """Hand shapes paired with the object (index within a world), [H]."""
        self.shape_slot_start = wp.array(np.concatenate([[0], np.cumsum(counts)]).astype(np.int32), dtype=int,
                                         device=dev)
        """Slots of hand shape ``h``: ``shape_slot_start[h] … shape_slot_start[h + 1] − 1``, [H + 1]."""
        self.slot_shape = wp.array(np.repeat(hand_shapes, counts).astype(np.int32), dtype=int, device=dev)
        self.slot_point = wp.array(np.concatenate(points).astype(np.float32), dtype=wp.vec3, device=dev)
        self.slot_radius = wp.array(np.concatenate(radius).astype(np.float32), dtype=float, device=dev)
        self._build_grids(model, grid_res)
        self.contacts = newton.Contacts(W * self.rows_per_world, 0, device=dev)
        """The contact buffer the solver reads: ``rows_per_world`` fixed rows per world (unused ones: shape −1)."""
        shape2d = (max(S, 1), W)
        self.active = wp.zeros(shape2d, dtype=int, device=dev)
        self.point0 = wp.zeros(shape2d, dtype=wp.vec3, device=dev)
        self.point1 = wp.zeros(shape2d, dtype=wp.vec3, device=dev)
        self.normal = wp.zeros(shape2d, dtype=wp.vec3, device=dev)
        self.margin0 = wp.zeros(shape2d, dtype=float, device=dev)
        self.margin1 = wp.zeros(shape2d, dtype=float, device=dev)
        self.separation = wp.zeros(shape2d, dtype=float, device=dev)
        self.shape_active = wp.zeros((max(H, 1), W), dtype=int, device=dev)
        """Active samples of each hand shape and world in the last step, before reduction, [H, W]."""
        self.world_done = wp.zeros(W, dtype=int, device=dev)
        """1 for a world whose verdict is decided (:meth:`set_decided`): it gets no contacts, [W]."""
        self.row_overflow = wp.zeros(W, dtype=int, device=dev)
        """Sticky per-world flag [W]: 1 once a step needed more solver constraint rows than ``njmax``."""
        mjw = getattr(solver, "mjw_data", None)
        self.solver_rows = (mjw.nefc, int(mjw.njmax)) if mjw is not None else None
        """The solver's per-world constraint-row count (MuJoCo Warp's ``nefc``, unclamped) and capacity, or None."""
        self.model = model
        stiffness = STIFFNESS if stiffness is None else float(stiffness)
        if solver is not None:
            self._scale_stiffness(solver, stiffness)
        elif stiffness != 1.0:
            raise SimulationError(f"sdf collider: stiffness = {stiffness} needs the solver (SdfCollider(solver=...))")

    @staticmethod
    def _scale_stiffness(solver, stiffness: float) -> None:
        """Every geom's contact time constant divided by ``sqrt(stiffness)`` (only hand–object contacts exist here):
        the static depth of a contact under a given force falls by ``stiffness``, as with that many parallel rows."""
        if stiffness <= 0.0:
            raise SimulationError(f"sdf collider: stiffness = {stiffness} must be positive")
        if stiffness == 1.0:
            return
        solref = solver.mjw_model.geom_solref
        values = solref.numpy()
        values[..., 0] /= np.sqrt(stiffness)
        solref.assign(values)

    def _build_grids(self, model, res: int) -> None:
        """One coarse SDF grid (exact distances at the nodes, winding-number sign) per distinct object mesh."""
        ptr = model.shape_source_ptr.numpy()
        spw, obj = self.shapes_per_world, self.object_shape
        world_ptr = ptr[obj::spw][: self.worlds]
        unique_ptr, world_grid = np.unique(world_ptr, return_inverse=True)
        sources = model.shape_source
        vertices = [sources[obj + spw * int(np.flatnonzero(world_ptr == mesh_id)[0])].vertices
                    for mesh_id in unique_ptr]
        self.grid_res = res
        self.shape_source_ptr = wp.array(ptr.astype(np.uint64), dtype=wp.uint64, device=self.device)
        """The mesh of every shape (the model's ``shape_source_ptr``; :meth:`set_objects` changes the objects')."""
        self.world_grid = wp.zeros(self.worlds, dtype=int, device=self.device)
        self.grid_values = None
        self._fill_grids(unique_ptr, vertices, world_grid)

    def _fill_grids(self, mesh_ids, vertices, world_grid: np.ndarray) -> bool:
        """Grids of the meshes ``mesh_ids`` (their ``vertices`` in the object frame), world ``w`` using grid
        ``world_grid[w]``; returns whether the grid arrays were reallocated (more meshes than they hold)."""
        res = self.grid_res
        grown = self.grid_values is None or len(mesh_ids) > self.grid_origin.shape[0]
        if grown:
            self.grid_values = wp.zeros(len(mesh_ids) * res**3, dtype=float, device=self.device)
            self.grid_origin = wp.zeros(len(mesh_ids), dtype=wp.vec3, device=self.device)
            self.grid_cell = wp.zeros(len(mesh_ids), dtype=float, device=self.device)
        origins = self.grid_origin.numpy().copy()
        cells = self.grid_cell.numpy().copy()
        for g, (mesh_id, v) in enumerate(zip(mesh_ids, vertices, strict=True)):
            v = np.asarray(v, dtype=np.float64)
            lo, hi = v.min(axis=0), v.max(axis=0)
            side = float(np.max(hi - lo))
            pad = 0.05 * side + 0.005  # the mesh stays inside the box, so outside it the box distance is a bound
            total = side + 2.0 * pad
            origin = 0.5 * (lo + hi) - 0.5 * total
            cell = total / (res - 1)
            wp.launch(sdf_kernels.build_grid_kernel, dim=(res, res, res),
                      inputs=[wp.uint64(int(mesh_id)), wp.vec3(*origin.astype(np.float32)), float(cell), res,
                              g * res**3, 2.0 * total],
                      outputs=[self.grid_values], device=self.device)
            origins[g], cells[g] = origin, cell
        self.grid_origin.assign(origins)
        self.grid_cell.assign(cells)
        self.world_grid.assign(np.asarray(world_grid, dtype=np.int32))
        return grown

    def set_objects(self, mesh_ids, vertices, world_object: np.ndarray) -> bool:
        """Hold other objects: world ``w`` gets mesh ``mesh_ids[world_object[w]]`` (a ``wp.Mesh`` id on this device,
        ``vertices`` its points in the object frame) and that mesh's grid, every flag is cleared and no world is
        decided. In place (a captured step stays valid) unless the grids need more room: returns whether arrays were
        reallocated (a captured step must then be captured again)."""
        world_object = np.asarray(world_object, dtype=np.int64)
        if world_object.shape != (self.worlds,):
            raise SimulationError(f"sdf collider: world_object has shape {world_object.shape}; expected "
                                  f"[{self.worlds}]")
        ptr = self.shape_source_ptr.numpy().copy()
        ptr[self.object_shape::self.shapes_per_world] = np.asarray(mesh_ids, dtype=np.uint64)[world_object]
        self.shape_source_ptr.assign(ptr)
        grown = self._fill_grids(list(mesh_ids), vertices, world_object)
        self.row_overflow.zero_()
        self.world_done.zero_()
        return grown

    def collide(self, state) -> None:
        """Contacts of ``state`` into :attr:`contacts` and the overflow flags; kernel launches only."""
        m, c, W = self.model, self.contacts, self.worlds
        if self.solver_rows is not None:  # the rows of the step before this one
            wp.launch(kern.note_row_overflow_kernel, dim=W, inputs=[self.solver_rows[1], self.solver_rows[0]],
                      outputs=[self.row_overflow], device=self.device)
        c.clear()
        if self.slots:
            wp.launch(kern.sdf_slot_contacts_kernel, dim=(self.slots, W),
                      inputs=[m.shape_body, m.shape_transform, m.shape_margin, m.shape_gap, self.shape_source_ptr,
                              self.shapes_per_world, self.object_shape, self.slot_shape, self.slot_point,
                              self.slot_radius, self.world_grid, self.grid_values, self.grid_origin, self.grid_cell,
                              self.grid_res, state.body_q, self.world_done],
                      outputs=[self.active, self.point0, self.point1, self.normal, self.margin0, self.margin1,
                               self.separation],
                      device=self.device)
            wp.launch(kern.sdf_reduce_contacts_kernel, dim=(self.hand_shape.shape[0], W),
                      inputs=[m.shape_body, self.shapes_per_world, self.object_shape, self.hand_shape,
                              self.shape_slot_start, self.slot_point, self.rows_per_shape, state.body_q,
                              self.active, self.point0,
                              self.point1, self.normal, self.margin0, self.margin1, self.separation],
                      outputs=[c.rigid_contact_shape0, c.rigid_contact_shape1, c.rigid_contact_point0,
                               c.rigid_contact_point1, c.rigid_contact_offset0, c.rigid_contact_offset1,
                               c.rigid_contact_normal, c.rigid_contact_margin0, c.rigid_contact_margin1,
                               c.rigid_contact_tids, self.shape_active],
                      device=self.device)
        wp.launch(kern.set_contact_count_kernel, dim=1, inputs=[W * self.rows_per_world],
                  outputs=[c.rigid_contact_count], device=self.device)

    def dropped(self) -> np.ndarray:
        """Per world [W] bool (host sync): whether any step so far needed more solver constraint rows than
        ``njmax`` (MuJoCo Warp then drops the excess rows). Contact rows cannot overflow: every hand shape has fixed
        rows for all the contacts it keeps (``nconmax`` is checked against them when the collider is built)."""
        flag = self.row_overflow.numpy() != 0
        if self.solver_rows is not None:
            flag |= self.solver_rows[0].numpy()[: self.worlds] > self.solver_rows[1]  # the last step
        return flag

    def set_decided(self, decided: np.ndarray) -> None:
        """Worlds whose verdict is decided (``decided [W]`` bool) get no more contacts: their constraint rows
        leave the solve (host → device copy, outside the captured step)."""
        self.world_done.assign(np.asarray(decided, dtype=np.int32))

    def load(self) -> dict[str, int]:
        """Collision load of the last step (host sync): ``slots`` (samples tested per world), ``active_samples``
        (samples within reach, all worlds), ``contacts`` (rows used after reduction, all worlds),
        ``max_world_contacts`` (the most in one world) and ``rows_per_world``."""
        live = (self.contacts.rigid_contact_shape0.numpy() >= 0).reshape(self.worlds, self.rows_per_world)
        return {"slots": self.slots, "active_samples": int(self.shape_active.numpy().sum()),
                "contacts": int(live.sum()), "max_world_contacts": int(live.sum(axis=1).max()),
                "rows_per_world": self.rows_per_world}
