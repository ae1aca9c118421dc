"""The palm-contact term (kernels/palm.py, energy/palm.py): value against a NumPy reference, finite-difference
gradient, determinism, the per-grasp marks, and that it is off (no launch, no change) by default."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "kernels"))
import kernel_cases as kc  # noqa: E402

from adfg_warp.energy import GraspEnergy, LossOptions, grid_object_sdf  # noqa: E402
from adfg_warp.energy.geometry import HandGeometry  # noqa: E402
from adfg_warp.energy.palm import PalmContact  # noqa: E402

CONTACT_LINK = np.array([0, 0, 1, 0, 3])
"""Links of the toy hand's contacts: 0, 1, 3 on the root link (the palm patch)."""
PALM = np.flatnonzero(CONTACT_LINK == 0)


def _hand(device) -> HandGeometry:
    return HandGeometry.from_arrays(
        link_count=kc.LINK_COUNT, prim_link=kc.PRIM_LINK, prim_type=kc.PRIM_TYPE, prim_X_link=kc.prim_X_link(),
        prim_size=kc.PRIM_SIZE, prim_pair=kc.PRIM_PAIR, surface_link=np.repeat(np.arange(kc.LINK_COUNT),
                                                                               kc.SURFACE_PER_LINK),
        anchor_func_offsets=kc.ANCHOR_FUNC_OFFSETS, anchor_grasp_count=kc.ANCHOR_GRASP_COUNT,
        contact_count=kc.CONTACT_COUNT, device=device, contact_link=CONTACT_LINK)


def _case(device, seed=0, B=6):
    objects = kc.build_objects(device)
    arrays = kc.batch_arrays(np.arange(B) % 2, seed=seed, spread=0.07)
    batch = kc.to_batch(arrays, device)
    batch.palm_grasp = wp.array((np.arange(B) % 3 != 2).astype(np.int32), dtype=wp.int32, device=device)
    return objects, arrays, batch


def _run(objects, hand, batch, weight, target):
    term = PalmContact(objects, hand, batch.grasp_count)
    total = wp.zeros(batch.grasp_count, dtype=float, device=objects.device, requires_grad=True)
    term.add(batch, weight, target, total)
    return term, total


def _reference(objects, batch, weight, target):
    """NumPy: min over the palm patch of the (separately tested) grid SDF; energy, gap, nearest contact index."""
    sdf = grid_object_sdf(objects, batch.grasp_object, batch.contact_points).numpy()[:, PALM]
    marked = batch.palm_grasp.numpy() != 0
    gap = np.where(marked, sdf.min(axis=1), 0.0)
    energy = np.where(marked, weight * np.maximum(gap - target, 0.0), 0.0)
    return energy, gap, PALM[sdf.argmin(axis=1)]


def test_palm_index_is_the_root_links_contacts(device):
    hand = _hand(device)
    np.testing.assert_array_equal(hand.palm_index.numpy(), PALM)
    assert kc.build_hand(device).palm_index is None  # no contact links given: no palm patch


def test_value_matches_numpy_reference(device):
    objects, _, batch = _case(device)
    hand = _hand(device)
    for weight, target in ((3.0, 0.0), (100.0, 0.004)):
        term, total = _run(objects, hand, batch, weight, target)
        energy, gap, nearest = _reference(objects, batch, weight, target)
        np.testing.assert_allclose(total.numpy(), energy, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(term.gap.numpy(), gap, rtol=1e-6, atol=1e-9)
        marked = batch.palm_grasp.numpy() != 0
        np.testing.assert_array_equal(term.nearest.numpy()[marked], nearest[marked])
    assert (energy[~marked] == 0).all() and (energy[marked] > 0).any() and (gap[marked] > 0.004).any()


def test_gradient_matches_finite_differences(device):
    objects, arrays, batch = _case(device, seed=1)
    hand, weight, target = _hand(device), 10.0, 0.001
    tape = wp.Tape()
    with tape:
        term, total = _run(objects, hand, batch, weight, target)
    tape.backward(grads={total: wp.ones(batch.grasp_count, dtype=float, device=device)})
    grad = batch.contact_points.grad.numpy()
    _, gap, nearest = _reference(objects, batch, weight, target)
    marked = batch.palm_grasp.numpy() != 0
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
                other.palm_grasp = batch.palm_grasp
                energies.append(_run(objects, hand, other, weight, target)[1].numpy()[b])
            fd = (energies[0] - energies[1]) / (2 * eps)
            np.testing.assert_allclose(grad[b, k, axis], fd, rtol=2e-2, atol=2e-2 * weight)
            checked += 1
        others = [i for i in range(kc.CONTACT_COUNT) if i != k]
        assert (grad[b, others] == 0).all()  # only the nearest palm point is pulled
    assert checked >= 3
    assert (grad[~marked] == 0).all()
    assert np.abs(grad[marked]).max() > 0.1 * weight


def test_deterministic(device):
    objects, _, batch = _case(device, seed=2)
    hand = _hand(device)
    outs = []
    for _ in range(2):
        batch.contact_points.grad.zero_()
        tape = wp.Tape()
        with tape:
            term, total = _run(objects, hand, batch, 7.0, 0.0)
        tape.backward(grads={total: wp.ones(batch.grasp_count, dtype=float, device=device)})
        outs.append((total.numpy().copy(), term.gap.numpy().copy(), batch.contact_points.grad.numpy().copy()))
    for a, b in zip(*outs):
        np.testing.assert_array_equal(a, b)


def test_energy_adds_the_term_only_when_weighted_and_marked(device):
    objects, _, batch = _case(device, seed=3)
    hand = _hand(device)
    off = GraspEnergy(objects, hand, batch.grasp_count)  # packaged options: palm_weight = 0
    assert off.options.palm_weight == 0.0
    base = off.evaluate(batch).numpy().copy()
    on = GraspEnergy(objects, hand, batch.grasp_count, options=LossOptions(palm_weight=50.0))
    with_term = on.evaluate(batch).numpy()
    energy, _, _ = _reference(objects, batch, 50.0, on.options.palm_target)
    np.testing.assert_allclose(with_term - base, energy, rtol=1e-4, atol=1e-6)
    batch.palm_grasp = None
    np.testing.assert_array_equal(on.evaluate(batch).numpy(), base)
