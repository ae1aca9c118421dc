"""Bookkeeping kernels of the six-axis simulation (adfg_warp/validation/six_axis.py)."""

from __future__ import annotations

import warp as wp


@wp.kernel(enable_backward=False)
def note_contact_overflow_kernel(
    triangle_pairs: wp.array(dtype=wp.int32),
    max_triangle_pairs: int,
    dropped_candidates: wp.array(dtype=wp.int32),
    flag: wp.array(dtype=wp.int32),
):
    """Sets ``flag[0] = 1`` (sticky) when the collide step just run staged more triangle pairs than its buffer holds
    or dropped mesh contact candidates; dim 1. Launched after every collide, so it can sit in a captured graph."""
    if triangle_pairs[0] > max_triangle_pairs or dropped_candidates[0] > 0:
        flag[0] = 1
