"""kernels/contacts.py: the sticky contact-overflow flag of the six-axis simulation (not differentiable)."""

from __future__ import annotations

import numpy as np
import warp as wp
from adfg_warp.kernels.contacts import note_contact_overflow_kernel


def _flag_after(cases, device):
    """Launch the kernel once per (pairs, max, dropped) case on one flag; the flag after each launch."""
    flag = wp.zeros(1, dtype=wp.int32, device=device)
    out = []
    for pairs, max_pairs, dropped in cases:
        wp.launch(note_contact_overflow_kernel, dim=1,
                  inputs=[wp.array([pairs], dtype=wp.int32, device=device), max_pairs,
                          wp.array([dropped], dtype=wp.int32, device=device)], outputs=[flag], device=device)
        out.append(int(flag.numpy()[0]))
    return out


def test_flag_matches_reference_and_sticks(device):
    cases = [(10, 100, 0), (100, 100, 0), (101, 100, 0), (5, 100, 0), (0, 100, 3)]
    # NumPy reference: running OR of (pairs > max or dropped > 0)
    ref = np.logical_or.accumulate([p > m or d > 0 for p, m, d in cases]).astype(int).tolist()
    assert _flag_after(cases, device) == ref == [0, 0, 1, 1, 1]
    assert _flag_after([(0, 100, 3)], device) == [1]
    assert _flag_after(cases, device) == _flag_after(cases, device)  # deterministic
