"""Bookkeeping kernels of the six-axis simulation's colliders (adfg_warp/validation/colliders.py)."""

from __future__ import annotations

import warp as wp


@wp.kernel(enable_backward=False)
def note_contact_overflow_kernel(
    # Data in:
    triangle_pairs_in: wp.array(dtype=wp.int32),
    dropped_candidates_in: wp.array(dtype=wp.int32),
    # In:
    max_triangle_pairs: int,
    # Data out:
    overflow_out: wp.array(dtype=wp.int32),
):
    """Sets ``overflow_out[0] = 1`` (sticky: never cleared) when the collide step just run staged more triangle
    pairs than its buffer holds (``triangle_pairs_in[0] > max_triangle_pairs``) or dropped mesh contact candidates
    (``dropped_candidates_in[0] > 0``); dim 1. Launched after every collide, so it can sit in a captured graph."""
    if triangle_pairs_in[0] > max_triangle_pairs or dropped_candidates_in[0] > 0:
        overflow_out[0] = 1
