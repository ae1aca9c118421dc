"""Contact generation of the six-axis simulation: one collider per simulation, chosen by ``six_axis.collider``.

A collider owns the ``newton.Contacts`` buffer that ``SolverMuJoCo`` reads (``use_mujoco_contacts=False``) and
fills it once per step with :meth:`collide`, which launches kernels only (no allocation, no host sync), so the step
can be captured in a CUDA graph. It also keeps a sticky device flag that is set when a step dropped contacts
(its buffers were too small), read once per simulation with :meth:`dropped`.

Every collider has the same surface: ``name``, ``contacts``, ``collide(state)``, ``dropped()`` (a bool, or one
per world), ``set_decided(mask)`` (worlds whose verdict is decided; a collider may stop colliding them) and
``load()`` (its collision load after the last step, for ``contact_probe``). :func:`make_collider` builds the one that
``SixAxisConfig.collider`` names.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import warp as wp

from adfg_warp.errors import ConfigError
from adfg_warp.kernels.contacts import note_contact_overflow_kernel

if TYPE_CHECKING:
    from adfg_warp.validation.config import SixAxisConfig

COLLIDERS = ("mesh", "sdf")
"""Allowed values of ``six_axis.collider``: ``mesh`` (:class:`MeshCollider`, the reference) and ``sdf``
(:class:`~adfg_warp.validation.sdf_collider.SdfCollider`: sample points of the hand primitives against the object's
signed distance, a handful of contacts per primitive)."""


class MeshCollider:
    """``collider: mesh``: Newton's ``CollisionPipeline``, the hand's primitives against every triangle of each
    object's collision mesh (concave parts stay concave).

    Room for every contact the solver can take (``nconmax`` per world), because the default buffer overflows on mesh
    objects held by a whole hand and dropped contacts would change the result; ``max_triangle_pairs`` from
    :meth:`SixAxisConfig.triangle_pairs`.
    """

    name = "mesh"

    def __init__(self, cfg: SixAxisConfig, model, worlds: int):
        import newton

        self.device = model.device
        self.pipeline = newton.CollisionPipeline(model, deterministic=cfg.deterministic,
                                                 rigid_contact_max=cfg.nconmax * worlds,
                                                 max_triangle_pairs=cfg.triangle_pairs(worlds))
        self.contacts = self.pipeline.contacts()
        """The contact buffer the solver reads (``newton.Contacts``, ``nconmax`` rows per world)."""
        narrow = self.pipeline.narrow_phase
        reducer = getattr(narrow, "global_contact_reducer", None)
        zero = wp.zeros(1, dtype=wp.int32, device=self.device)
        pairs = getattr(narrow, "triangle_pairs_count", None)
        self.contacts_dropped_inputs = [pairs if pairs is not None else zero,
                                        reducer.buffer_overflows if reducer is not None else zero,
                                        int(getattr(narrow, "max_triangle_pairs", 0))]
        """Inputs of :func:`note_contact_overflow_kernel`: staged triangle pairs [1], dropped mesh contact
        candidates [1] (device counters of Newton's narrow phase) and the triangle-pair capacity."""
        self.overflow = wp.zeros(1, dtype=wp.int32, device=self.device)
        """Sticky flag [1]: 1 once any step dropped triangle pairs or contact candidates."""

    def collide(self, state) -> None:
        """Contacts of ``state`` into :attr:`contacts`, then the overflow flag; kernel launches only."""
        self.pipeline.collide(state, self.contacts)
        wp.launch(note_contact_overflow_kernel, dim=1, inputs=self.contacts_dropped_inputs, outputs=[self.overflow],
                  device=self.device)

    def dropped(self) -> bool:
        """Whether any step so far dropped contacts (reads the device flag: a host sync)."""
        return bool(self.overflow.numpy()[0])

    def set_decided(self, decided) -> None:
        """Nothing: Newton's pipeline collides every world (the mesh test stays the reference, unchanged)."""

    def load(self) -> dict[str, int]:
        """Collision load of the last step (host sync): ``triangle_pairs`` staged by the narrow phase (pairs beyond
        ``max_triangle_pairs`` are dropped), ``contact_candidates`` and ``dropped_candidates`` (mesh contact
        candidates before reduction, held in a buffer of ``max_triangle_pairs`` entries) and ``contacts``."""
        narrow = self.pipeline.narrow_phase
        pairs = narrow.triangle_pairs_count
        reducer = getattr(narrow, "global_contact_reducer", None)
        return {"triangle_pairs": int(pairs.numpy()[0]) if pairs is not None else 0,
                "max_triangle_pairs": int(narrow.max_triangle_pairs),
                "contact_candidates": int(reducer.contact_count.numpy()[0]) if reducer is not None else 0,
                "dropped_candidates": int(reducer.buffer_overflows.numpy()[0]) if reducer is not None else 0,
                "contacts": int(self.contacts.rigid_contact_count.numpy()[0])}


def solver_capacity(cfg: SixAxisConfig, model, worlds: int) -> SixAxisConfig:
    """``cfg`` with room in the solver for every contact row the collider gives ``model``: the sdf collider gives
    each hand shape ``ROWS_PER_SHAPE`` rows, so a hand of many primitives (LEAP: 71, 1,136 rows) raises
    ``nconmax`` to that, and ``njmax`` in the same ratio; ``cfg``'s own values are the floor (the built-in hands
    fit them, so their results do not change)."""
    if cfg.collider != "sdf":
        return cfg
    from adfg_warp.validation.sdf_collider import contact_rows

    need = contact_rows(model, worlds)
    if need <= cfg.nconmax:
        return cfg
    return replace(cfg, nconmax=need, njmax=-(-cfg.njmax * need // max(cfg.nconmax, 1)))


def make_collider(cfg: SixAxisConfig, model, worlds: int, solver=None):
    """The collider ``cfg.collider`` names, for ``model`` of ``worlds`` worlds; ``solver`` (the simulation's
    ``SolverMuJoCo``) lets the sdf collider flag steps whose constraint rows overflowed ``njmax``."""
    if cfg.collider == "mesh":
        return MeshCollider(cfg, model, worlds)
    if cfg.collider == "sdf":
        from adfg_warp.validation.sdf_collider import SdfCollider

        return SdfCollider(cfg, model, worlds, solver=solver)
    raise ConfigError(f"validation config six_axis.collider = {cfg.collider!r}: allowed values are "
                      f"{', '.join(COLLIDERS)}")
