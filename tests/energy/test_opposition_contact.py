"""The opposition-contact term (kernels/opposition.py, energy/opposition.py): value against a NumPy reference,
finite-difference gradient, determinism, per-grasp patches and weights, and that it is off by default."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "kernels"))
import kernel_cases as kc  # noqa: E402

from adfg_warp.energy import GraspEnergy, grid_object_sdf  # noqa: E402
from adfg_warp.energy.geometry import HandGeometry  # noqa: E402
from adfg_warp.energy.opposition import OppositionContact  # noqa: E402
from adfg_warp.errors import KernelInputError  # noqa: E402

CONTACT_LINK = np.array([0, 0, 1, 0, 3])
"""Links of the toy hand's contacts: 0, 1, 3 on the root link (a palm patch), 2 on link 1, 4 on link 3."""
PATCH_LINK = np.array([0, 3, 0, 2, 0, 1])
"""Patch link per grasp of the cases: link 2 has no contact candidate (grasp 3 adds nothing)."""
WEIGHT = np.array([3.0, 100.0, 0.0, 5.0, 40.0, 7.0])


def _hand(device) -> HandGeometry:
    return HandGeometry.from_arrays(
        link_count=kc.LINK_COUNT, prim_link=kc.PRIM_LINK, prim_type=kc.PRIM_TYPE, prim_X_link=kc.prim_X_link(),
        prim_size=kc.PRIM_SIZE, prim_pair=kc.PRIM_PAIR, surface_link=np.repeat(np.arange(kc.LINK_COUNT),
                                                                               kc.SURFACE_PER_LINK),
        anchor_func_offsets=kc.ANCHOR_FUNC_OFFSETS, anchor_grasp_count=kc.ANCHOR_GRASP_COUNT,
        contact_count=kc.CONTACT_COUNT, device=device, contact_link=CONTACT_LINK)


def _case(device, seed=0, B=6):
    objects = kc.build_objects(device)
    arrays = kc.batch_arrays(np.arange(B) % 2, seed=seed, spread=0.1)
    batch = kc.to_batch(arrays, device)
    _mark(batch, device, WEIGHT)
    return objects, arrays, batch


def _mark(batch, device, weight):
    batch.patch_link = wp.array(PATCH_LINK.astype(np.int32), dtype=wp.int32, device=device)
    batch.patch_weight = wp.array(np.asarray(weight, np.float32), dtype=float, device=device)


def _run(objects, hand, batch, target):
    term = OppositionContact(objects, hand, batch.grasp_count)
    total = wp.zeros(batch.grasp_count, dtype=float, device=objects.device, requires_grad=True)
    term.add(batch, target, total)
    return term, total


def _reference(objects, batch, target):
    """NumPy: min over each grasp's patch of the (separately tested) grid SDF; energy, gap, nearest contact."""
    sdf = grid_object_sdf(objects, batch.grasp_object, batch.contact_points).numpy()
    on = CONTACT_LINK[None, :] == PATCH_LINK[:, None]
    weight = batch.patch_weight.numpy()
    active = on.any(axis=1) & (weight != 0)
    masked = np.where(on, sdf, np.inf)
    gap = np.where(active, masked.min(axis=1), 0.0)
    energy = np.where(active, weight * np.maximum(gap - target, 0.0), 0.0)
    return energy, gap, np.where(active, masked.argmin(axis=1), -1)


def test_contact_links_given_or_not(device):
    np.testing.assert_array_equal(_hand(device).contact_link.numpy(), CONTACT_LINK)
    assert kc.build_hand(device).contact_link is None  # no contact links: the term is a no-op


def test_value_matches_numpy_reference(device):
    objects, _, batch = _case(device)
    hand = _hand(device)
    positive = []
    for target in (0.0, 0.004):
        term, total = _run(objects, hand, batch, target)
        energy, gap, nearest = _reference(objects, batch, target)
        np.testing.assert_allclose(total.numpy(), energy, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(term.gap.numpy(), gap, rtol=1e-6, atol=1e-9)
        np.testing.assert_array_equal(term.nearest.numpy(), nearest)
        positive.append(int((energy > 0).sum()))
    assert nearest[2] == -1 and nearest[3] == -1 and set(nearest[[0, 1, 4, 5]]) >= {4, 2}
    assert positive[0] >= 3 and positive[1] >= 1  # grasps 0, 1, 4, 5 have a patch; some are outside the object


def test_gradient_matches_finite_differences(device):
    objects, arrays, batch = _case(device, seed=1)
    hand, target = _hand(device), 0.001
    tape = wp.Tape()
    with tape:
        term, total = _run(objects, hand, batch, target)
    tape.backward(grads={total: wp.ones(batch.grasp_count, dtype=float, device=device)})
    grad = batch.contact_points.grad.numpy()
    _, gap, nearest = _reference(objects, batch, target)
    marked = nearest >= 0
    eps = 1e-4
    checked = 0
    for b in np.flatnonzero(marked & (gap > target + 2 * eps)):
        k = nearest[b]
        for axis in range(3):
            energies = []
            for sign in (1.0, -1.0):
                moved = {**arrays, "contact_points": arrays["contact_points"].copy()}
                moved["contact_points"][b, k, axis] += sign * eps
                other = kc.to_batch(moved, device, requires_grad=False)
                _mark(other, device, WEIGHT)
                energies.append(_run(objects, hand, other, target)[1].numpy()[b])
            fd = (energies[0] - energies[1]) / (2 * eps)
            np.testing.assert_allclose(grad[b, k, axis], fd, rtol=2e-2, atol=2e-2 * WEIGHT[b])
            checked += 1
        others = [i for i in range(kc.CONTACT_COUNT) if i != k]
        assert (grad[b, others] == 0).all()  # only the nearest patch point is pulled
    assert checked >= 6
    assert (grad[~marked] == 0).all()
    assert np.abs(grad[marked]).max() > 1.0


def test_deterministic(device):
    """One term reused over runs (as the optimizer reuses it every step): the same batch gives bit-identical values
    and gradients, and a grasp switched off in between keeps nothing of its earlier run (gap 0, no nearest)."""
    objects, _, batch = _case(device, seed=2)
    term = OppositionContact(objects, _hand(device), batch.grasp_count)
    weights = batch.patch_weight.numpy().copy()
    assert weights[0] != 0.0
    outs = []
    for run in range(3):
        if run == 2:
            weights[0] = 0.0
            batch.patch_weight = wp.array(weights, dtype=float, device=device)
        batch.contact_points.grad.zero_()
        total = wp.zeros(batch.grasp_count, dtype=float, device=device, requires_grad=True)
        tape = wp.Tape()
        with tape:
            term.add(batch, 0.0, total)
        tape.backward(grads={total: wp.ones(batch.grasp_count, dtype=float, device=device)})
        outs.append((total.numpy().copy(), term.gap.numpy().copy(), term.nearest.numpy().copy(),
                     batch.contact_points.grad.numpy().copy()))
    for a, b in zip(outs[0], outs[1]):
        np.testing.assert_array_equal(a, b)
    total, gap, nearest, grad = outs[2]
    assert gap[0] == 0.0 and nearest[0] == -1 and total[0] == 0.0 and (grad[0] == 0).all()
    for a, b in zip(outs[0], outs[2]):
        np.testing.assert_array_equal(a[1:], b[1:])


def test_energy_adds_the_term_only_with_per_grasp_weights(device):
    objects, _, batch = _case(device, seed=3)
    energy = GraspEnergy(objects, _hand(device), batch.grasp_count)
    with_term = energy.evaluate(batch).numpy().copy()
    expected, _, _ = _reference(objects, batch, energy.options.opposition_target)
    batch.patch_weight = None
    base = energy.evaluate(batch).numpy()
    np.testing.assert_allclose(with_term - base, expected, rtol=1e-4, atol=1e-6)
    assert (expected > 0).any()
    _mark(batch, device, WEIGHT)
    batch.patch_weight = wp.zeros(batch.grasp_count + 1, dtype=float, device=device)  # one weight too many
    with pytest.raises(KernelInputError, match="patch_weight"):
        energy.evaluate(batch)


def test_weights_from_the_config_are_off_by_default():
    from types import SimpleNamespace

    from adfg_warp.energy import default_loss_config
    from adfg_warp.energy.config import LossOptions
    from adfg_warp.synthesis.opposition import opposition_patches

    hand = SimpleNamespace(gf_start_link=wp.array(np.array([0, 0, 4], np.int32), dtype=wp.int32, device="cpu"))
    loss = default_loss_config()
    assert opposition_patches(SimpleNamespace(loss=loss, hand=hand, device="cpu"), np.array([0, 2])) is None
    on = SimpleNamespace(options=LossOptions(opposition_palm_weight=2.0, opposition_pinch_weight=5.0))
    link, weight = opposition_patches(SimpleNamespace(loss=on, hand=hand, device="cpu"), np.array([2, 0, 1]))
    np.testing.assert_array_equal(link.numpy(), [4, 0, 0])
    np.testing.assert_array_equal(weight.numpy(), [5.0, 2.0, 2.0])
    assert opposition_patches(SimpleNamespace(loss=on, hand=hand, device="cpu"), None) is None
