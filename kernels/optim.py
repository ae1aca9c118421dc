"""Optimizer kernels: a per-column-learning-rate Adam step with box projection (joint limits) and NaN guard."""

from __future__ import annotations

import warp as wp


@wp.kernel
def adam_step_counted_kernel(
    # Model (of the optimizer: per-column rates and bounds, the schedule):
    lr: wp.array(dtype=float),
    lower: wp.array(dtype=float),
    upper: wp.array(dtype=float),
    lr_scale: wp.array(dtype=float),
    # In:
    beta1: float,
    beta2: float,
    eps: float,
    # Data in:
    step_in: wp.array(dtype=int),
    grad_in: wp.array2d(dtype=float),
    active_in: wp.array(dtype=int),
    # Data out (read and updated in place; the optimizer's own state, never read by the loss kernels):
    x_out: wp.array2d(dtype=float),
    m_out: wp.array2d(dtype=float),
    v_out: wp.array2d(dtype=float),
    finite_out: wp.array(dtype=int),
):
    """One Adam step of ``x_out [B, D]`` with per-column learning rates ``lr [D]``, projected onto
    ``[lower, upper]``; dim ``[B, D]``.

    The step number is read from the device (``step_in[0]``, counting from 1), so that one recorded launch (a CUDA
    graph of a whole optimization step) can be replayed for every step; advance the counter with
    :func:`step_advance_kernel` in a separate launch after this one. ``lr_scale [steps]`` is the learning-rate
    schedule (``lr_scale[step - 1]`` multiplies ``lr``). A non-finite gradient leaves the row unchanged and clears
    ``finite_out[b]``; rows with ``active_in[b] == 0`` are skipped."""
    b, d = wp.tid()
    g = grad_in[b, d]
    if not wp.isfinite(g):
        finite_out[b] = 0
        return
    if active_in[b] == 0:
        return
    step_index = step_in[0]
    step = float(step_index)
    m_new = beta1 * m_out[b, d] + (1.0 - beta1) * g
    v_new = beta2 * v_out[b, d] + (1.0 - beta2) * g * g
    m_out[b, d] = m_new
    v_out[b, d] = v_new
    m_hat = m_new / (1.0 - wp.pow(beta1, step))
    v_hat = v_new / (1.0 - wp.pow(beta2, step))
    x_new = x_out[b, d] - lr_scale[step_index - 1] * lr[d] * m_hat / (wp.sqrt(v_hat) + eps)
    x_out[b, d] = wp.clamp(x_new, lower[d], upper[d])


@wp.kernel
def step_advance_kernel(
    # Data out (read and updated in place):
    counter_out: wp.array(dtype=int),
):
    """``counter_out[0] += 1`` (launch with dim 1, after every launch that read the counter)."""
    counter_out[0] = counter_out[0] + 1
