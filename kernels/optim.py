"""Optimizer kernels: a per-column-learning-rate Adam step with box projection (joint limits) and NaN guard."""

from __future__ import annotations

import warp as wp


@wp.kernel
def adam_step_counted_kernel(
    # Model:
    lr: wp.array(dtype=float),
    lower: wp.array(dtype=float),
    upper: wp.array(dtype=float),
    beta1: float,
    beta2: float,
    eps: float,
    lr_scale: wp.array(dtype=float),
    # Data in:
    step_in: wp.array(dtype=int),
    grad: wp.array2d(dtype=float),
    active_in: wp.array(dtype=int),
    # Data in/out (state of this optimizer, never read by the loss kernels):
    x: wp.array2d(dtype=float),
    m: wp.array2d(dtype=float),
    v: wp.array2d(dtype=float),
    # Data out:
    finite_out: wp.array(dtype=int),
):
    """:func:`adam_step_kernel` with the step number read from the device (``step_in[0]``, counting from 1), so
    that one recorded launch (a CUDA graph of a whole optimization step) can be replayed for every step; advance
    the counter with :func:`step_advance_kernel` in a separate launch after this one. ``lr_scale [steps]`` is the
    learning-rate schedule (``lr_scale[step - 1]`` multiplies ``lr``)."""
    b, d = wp.tid()
    g = grad[b, d]
    if not wp.isfinite(g):
        finite_out[b] = 0
        return
    if active_in[b] == 0:
        return
    step_index = step_in[0]
    step = float(step_index)
    m_new = beta1 * m[b, d] + (1.0 - beta1) * g
    v_new = beta2 * v[b, d] + (1.0 - beta2) * g * g
    m[b, d] = m_new
    v[b, d] = v_new
    m_hat = m_new / (1.0 - wp.pow(beta1, step))
    v_hat = v_new / (1.0 - wp.pow(beta2, step))
    x_new = x[b, d] - lr_scale[step_index - 1] * lr[d] * m_hat / (wp.sqrt(v_hat) + eps)
    x[b, d] = wp.clamp(x_new, lower[d], upper[d])


@wp.kernel
def step_advance_kernel(counter: wp.array(dtype=int)):
    """``counter[0] += 1`` (launch with dim 1, after every launch that read the counter)."""
    counter[0] = counter[0] + 1
