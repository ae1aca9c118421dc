"""Deterministic per-grasp reductions of per-item partials into the per-grasp energy buffer (no float atomics).

Each reduction thread owns one grasp and loops over that grasp's row, so results are bit-identical run to run on
every device, and the adjoint is exact (sums in dynamic loops are differentiable in Warp; maxima are taken by
index, then read once after the loop).
"""

from __future__ import annotations

import warp as wp


@wp.func
def row_sum_func(partial: wp.array2d(dtype=float), b: int, count: int) -> float:
    """Σ ``partial[b, 0:count]``."""
    acc = float(0.0)
    for i in range(count):
        acc += partial[b, i]
    return acc


@wp.kernel
def row_sum_energy_kernel(
    # Data in:
    partial_in: wp.array2d(dtype=float),
    # In:
    scale: float,
    weight: float,
    column: int,
    # Data out:
    value_out: wp.array(dtype=float),
    energy_out: wp.array2d(dtype=float),
):
    """``value_out[b] = scale · Σ_i partial_in[b, i]``; ``energy_out[b, column] = weight · value_out[b]``;
    dim ``[B]``."""
    b = wp.tid()
    v = scale * row_sum_func(partial_in, b, partial_in.shape[1])
    value_out[b] = v
    energy_out[b, column] = weight * v


@wp.kernel
def row_max_kernel(
    # Data in:
    partial_in: wp.array2d(dtype=float),
    # Data out:
    value_out: wp.array(dtype=float),
):
    """``value_out[b] = max(0, max_i partial_in[b, i])`` (index search, then one read); dim ``[B]``."""
    b = wp.tid()
    best = int(-1)
    best_v = float(0.0)
    for i in range(partial_in.shape[1]):
        v = partial_in[b, i]
        if v > best_v:
            best_v = v
            best = i
    out = float(0.0)
    if best >= 0:
        out = partial_in[b, best]
    value_out[b] = out


@wp.kernel
def energy_total_kernel(
    # Data in:
    energy_in: wp.array2d(dtype=float),
    # Data out:
    total_out: wp.array(dtype=float),
):
    """``total_out[b] = Σ_t energy_in[b, t]``; dim ``[B]``."""
    b = wp.tid()
    total_out[b] = row_sum_func(energy_in, b, energy_in.shape[1])
