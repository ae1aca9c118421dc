"""kernels/contacts.py: the sticky contact-overflow flag of the six-axis colliders (not differentiable).

Values are checked against a NumPy reference of the flag, ``flag_k = flag_{k-1} or pairs_k > max_k or dropped_k > 0``,
on hand-picked boundary cases and on random sequences; determinism: repeated runs equal the reference every time.
"""

from __future__ import annotations

import numpy as np
import warp as wp
from adfg_warp.kernels.contacts import note_contact_overflow_kernel


def _flag_after(cases, device, start: int = 0) -> list[int]:
    """Launch the kernel once per ``(pairs, max_pairs, dropped)`` case on one flag that starts at ``start``; the flag
    after each launch."""
    flag = wp.array([start], dtype=wp.int32, device=device)
    out = []
    for pairs, max_pairs, dropped in cases:
        wp.launch(note_contact_overflow_kernel, dim=1,
                  inputs=[wp.array([pairs], dtype=wp.int32, device=device),
                          wp.array([dropped], dtype=wp.int32, device=device), int(max_pairs)],
                  outputs=[flag], device=device)
        out.append(int(flag.numpy()[0]))
    return out


def _reference(cases, start: int = 0) -> list[int]:
    """NumPy reference: running OR of ``pairs > max_pairs or dropped > 0``, from ``start``."""
    cases = np.asarray(cases, dtype=np.int64).reshape(-1, 3)
    step = (cases[:, 0] > cases[:, 1]) | (cases[:, 2] > 0)
    return np.logical_or.accumulate(np.concatenate([[bool(start)], step]))[1:].astype(int).tolist()


def _random_cases(seed: int, count: int) -> np.ndarray:
    """Random sequences around the thresholds: pairs within ±3 of the capacity, dropped candidates mostly 0."""
    rng = np.random.default_rng(seed)
    max_pairs = rng.integers(0, 1 << 20, size=count)
    pairs = np.clip(max_pairs + rng.integers(-3, 4, size=count), 0, None)
    dropped = np.where(rng.random(count) < 0.8, 0, rng.integers(1, 100, size=count))
    return np.stack([pairs, max_pairs, dropped], axis=1)


def _reference_each(cases) -> list[int]:
    """The reference flag of each case alone, on a fresh flag."""
    return [_reference([c])[0] for c in np.asarray(cases)]


def test_flag_values_match_numpy_reference(device):
    boundary = [(10, 100, 0), (100, 100, 0), (101, 100, 0), (5, 100, 0), (0, 100, 3)]
    assert _reference(boundary) == [0, 0, 1, 1, 1]  # the reference itself: equal is not over, once set it sticks
    assert _flag_after(boundary, device) == _reference(boundary)
    for case in boundary:  # each case alone, on a fresh flag
        assert _flag_after([case], device) == _reference([case])
    assert _flag_after([(0, 0, 0)], device, start=1) == [1]  # never cleared by the kernel
    assert _flag_after([(0, 100, 0), (0, 100, 1)], device) == [0, 1]  # a dropped candidate alone sets it
    for seed in range(3):
        cases = _random_cases(seed, 40)
        fresh = [_flag_after([tuple(c)], device)[0] for c in cases]
        assert fresh == _reference_each(cases)
        assert _flag_after([tuple(c) for c in cases], device) == _reference(cases)


def test_flag_is_deterministic(device):
    cases = [(0, 100, 0)] * 3 + [tuple(c) for c in _random_cases(7, 30)]
    ref = _reference(cases)
    assert 0 < sum(ref) < len(ref)  # the sequence sets the flag part-way through
    for _ in range(3):
        assert _flag_after(cases, device) == ref
