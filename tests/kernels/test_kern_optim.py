"""kernels/optim.py: the counted Adam step (per-column rates, schedule, projection, NaN guard) against NumPy."""

from __future__ import annotations

import numpy as np
import warp as wp
from adfg_warp.kernels.optim import adam_step_counted_kernel, step_advance_kernel


def _numpy_adam(x, m, v, grad, lr, lower, upper, lr_scale, beta1, beta2, eps, step, active):
    """Reference of one step (float64); returns (x, m, v, finite) after it."""
    x, m, v = x.copy(), m.copy(), v.copy()
    finite = np.ones(len(x), np.int32)
    for b in range(x.shape[0]):
        for d in range(x.shape[1]):
            g = grad[b, d]
            if not np.isfinite(g):
                finite[b] = 0
                continue
            if not active[b]:
                continue
            m[b, d] = beta1 * m[b, d] + (1 - beta1) * g
            v[b, d] = beta2 * v[b, d] + (1 - beta2) * g * g
            m_hat = m[b, d] / (1 - beta1**step)
            v_hat = v[b, d] / (1 - beta2**step)
            x[b, d] = np.clip(x[b, d] - lr_scale[step - 1] * lr[d] * m_hat / (np.sqrt(v_hat) + eps), lower[d], upper[d])
    return x, m, v, finite


BETAS_F32 = (float(np.float32(0.9)), float(np.float32(0.999)))
"""The kernel's betas as float32 values (``1 − β₂`` differs by 1e-5 relative from the float64 value)."""


def _run(device, steps: int, seed: int):
    rng = np.random.default_rng(seed)
    B, D = 5, 6
    lr = rng.uniform(0.01, 0.1, D)
    lower, upper = np.full(D, -np.inf), np.full(D, np.inf)
    lower[3:], upper[3:] = -0.05, 0.05  # joint-like columns with limits the steps reach
    lr_scale = np.linspace(1.0, 0.2, steps)
    active = np.array([1, 1, 0, 1, 1], np.int32)
    x0 = rng.uniform(-0.04, 0.04, (B, D))
    grads = rng.normal(size=(steps, B, D))
    grads[1, 3, 2] = np.nan  # grasp 3 turns non-finite at step 2
    f32 = lambda a: wp.array(np.asarray(a, np.float32), dtype=float, device=device)  # noqa: E731
    x, m, v = f32(x0), wp.zeros((B, D), dtype=float, device=device), wp.zeros((B, D), dtype=float, device=device)
    finite = wp.ones(B, dtype=int, device=device)
    counter = wp.array([1], dtype=int, device=device)
    model = [f32(lr), f32(lower), f32(upper), f32(lr_scale)]
    grad = wp.zeros((B, D), dtype=float, device=device)
    act = wp.array(active, dtype=int, device=device)
    ref = [x0.astype(np.float32).astype(np.float64), np.zeros((B, D)), np.zeros((B, D))]
    ref_finite = np.ones(B, np.int32)
    for s in range(steps):
        grad.assign(grads[s].astype(np.float32))
        wp.launch(adam_step_counted_kernel, dim=(B, D), inputs=[*model, 0.9, 0.999, 1e-8, counter, grad, act],
                  outputs=[x, m, v, finite], device=device)
        wp.launch(step_advance_kernel, dim=1, outputs=[counter], device=device)
        *ref, f = _numpy_adam(*ref, grads[s].astype(np.float32).astype(np.float64), lr.astype(np.float32),
                              lower, upper, lr_scale.astype(np.float32), *BETAS_F32, 1e-8, s + 1, active)
        ref_finite &= f
    return x.numpy(), m.numpy(), v.numpy(), finite.numpy(), int(counter.numpy()[0]), ref, ref_finite, x0


def test_adam_matches_numpy_and_is_deterministic(device):
    x, m, v, finite, counter, (rx, rm, rv), rfinite, x0 = _run(device, steps=4, seed=0)
    assert counter == 5
    np.testing.assert_array_equal(finite, rfinite)
    assert finite.tolist() == [1, 1, 1, 0, 1]
    np.testing.assert_allclose(x, rx, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(m, rm, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(v, rv, rtol=1e-5, atol=1e-9)
    np.testing.assert_array_equal(x[2], x0[2].astype(np.float32))  # inactive row untouched
    assert (np.abs(x[:, 3:]) <= 0.05 + 1e-7).all() and (np.abs(x[:, 3:]) > 0.05 - 1e-7).any()  # projection active
    again = _run(device, steps=4, seed=0)
    for a, b in zip((x, m, v, finite), again[:4]):
        np.testing.assert_array_equal(a, b)
