"""The opposition-contact term (issue 15; kernels/opposition.py): off unless the optimizer gives a batch per-grasp
weights (``loss_options.opposition_palm_weight`` / ``opposition_pinch_weight`` ≠ 0, synthesis/opposition.py)."""

from __future__ import annotations

import warp as wp

from adfg_warp.energy.geometry import HandBatch, HandGeometry
from adfg_warp.kernels import opposition as opposition_kernels
from adfg_warp.objects.model import ObjectModel


class OppositionContact:
    """Buffers and launches of the opposition-contact term for ``B`` grasps: grasp ``b`` gets
    ``batch.patch_weight[b] · max(gap − target, 0)``, gap = the smallest grid SDF of the contact candidates on link
    ``batch.patch_link[b]``, added to the energy's total. ``gap [B]`` holds the last gaps [m] (0 where off)."""

    def __init__(self, objects: ObjectModel, hand: HandGeometry, grasp_count: int):
        self.objects, self.hand, self.device = objects, hand, objects.device
        self.gap = wp.zeros(grasp_count, dtype=float, device=self.device)  # diagnostic only: no adjoint
        self.nearest = wp.zeros(grasp_count, dtype=wp.int32, device=self.device)

    def add(self, batch: HandBatch, target: float, total: wp.array) -> None:
        """Launch the term on the current tape (a no-op without per-grasp weights or contact links)."""
        if self.hand.contact_link is None or batch.patch_weight is None or batch.patch_link is None:
            return
        o, d, B = self.objects, self.device, batch.grasp_count
        grid = [o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res]
        wp.launch(opposition_kernels.patch_nearest_kernel, dim=B,
                  inputs=[*grid, self.hand.contact_link, batch.grasp_object, batch.contact_points, batch.patch_link,
                          batch.patch_weight],
                  outputs=[self.nearest], device=d, record_tape=False)
        wp.launch(opposition_kernels.patch_gap_energy_kernel, dim=B,
                  inputs=[*grid, float(target), batch.grasp_object, batch.contact_points, batch.patch_weight,
                          self.nearest],
                  outputs=[self.gap, total], device=d)
