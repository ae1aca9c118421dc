"""The palm-contact term of power grasps (issue 15; kernels/palm.py): off unless ``loss_options.palm_weight`` ≠ 0."""

from __future__ import annotations

import warp as wp

from adfg_warp.energy.geometry import HandBatch, HandGeometry
from adfg_warp.kernels import palm as palm_kernels
from adfg_warp.objects.model import ObjectModel


class PalmContact:
    """Buffers and launches of the palm-contact term for ``B`` grasps: the grasps ``batch.palm_grasp`` marks get
    ``weight · max(gap − target, 0)``, gap = the smallest grid SDF of the hand's palm patch
    (:attr:`HandGeometry.palm_index`), added to the energy's total. ``gap [B]`` holds the last palm gaps [m]
    (0 for unmarked grasps)."""

    def __init__(self, objects: ObjectModel, hand: HandGeometry, grasp_count: int):
        self.objects, self.hand, self.device = objects, hand, objects.device
        self.gap = wp.zeros(grasp_count, dtype=float, device=self.device, requires_grad=True)
        self.nearest = wp.zeros(grasp_count, dtype=wp.int32, device=self.device)

    def add(self, batch: HandBatch, weight: float, target: float, total: wp.array) -> None:
        """Launch the term on the current tape (a no-op for a hand without a palm patch)."""
        if self.hand.palm_index is None or batch.palm_grasp is None:
            return
        o, d, B = self.objects, self.device, batch.grasp_count
        self.gap.zero_()
        self.gap.grad.zero_()
        grid = [o.sdf_values, o.sdf_origin, o.sdf_cell, o.sdf_res]
        wp.launch(palm_kernels.palm_nearest_kernel, dim=B,
                  inputs=[*grid, self.hand.palm_index, batch.grasp_object, batch.contact_points, batch.palm_grasp],
                  outputs=[self.nearest], device=d, record_tape=False)
        wp.launch(palm_kernels.palm_gap_energy_kernel, dim=B,
                  inputs=[*grid, float(weight), float(target), batch.grasp_object, batch.contact_points,
                          batch.palm_grasp, self.nearest],
                  outputs=[self.gap, total], device=d)
