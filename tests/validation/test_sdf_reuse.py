"""One sdf simulation reused across batches (``Simulation.load``): the same grasps validated in one new simulation,
or split across batches of one reused simulation (other objects swapped in, the last batch padded), give
bit-identical results; the mesh collider is refused."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
import warp as wp
from validation_cases import ENCLOSE, OPEN, PINCH, box

from adfg_warp.errors import SimulationError
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.usd.convert import hand_arrays_from_spec
from adfg_warp.validation.config import SixAxisConfig
from adfg_warp.validation.simulation import Simulation
from adfg_warp.validation.six_axis import validate_grasps
from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

# Short test (10 settle steps, 5 per phase) with a closing ramp, so the ramp's restart is covered too.
CFG = SixAxisConfig(settle_time=0.02, phase_time=0.01, collider="sdf", squeeze_ramp_time=0.01)


def _shifted_box() -> ObjectAsset:
    """Another object: other extents and a centre of mass off the canonical origin (other mass properties)."""
    mesh = trimesh.creation.box(extents=(0.055, 0.1, 0.045)).subdivide()
    mesh.apply_translation((0.003, 0.004, -0.002))
    labels = np.where(mesh.triangles_center[:, 0] > 0.02, PartLabel.FUNCTIONAL, PartLabel.GRASP).astype(np.int8)
    return ObjectAsset("shifted_box", "test", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)


def _third_box() -> ObjectAsset:
    """A third object, first seen in the second batch (a stale mesh or grid of world 1 would show)."""
    mesh = trimesh.creation.box(extents=(0.05, 0.09, 0.05)).subdivide()
    mesh.apply_translation((-0.002, 0.0, 0.003))
    labels = np.where(mesh.triangles_center[:, 0] > 0.02, PartLabel.FUNCTIONAL, PartLabel.GRASP).astype(np.int8)
    return ObjectAsset("third_box", "test", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)


@pytest.mark.parametrize("device", ["cpu", pytest.param("cuda:0", marks=pytest.mark.skipif(
    not wp.is_cuda_available(), reason="no CUDA device: the captured graph replayed after a load is GPU-only"))])
def test_reused_batches_match_one_batch(monkeypatch, device):
    """Five grasps of three objects: one new simulation of all five (``reuse=False``, the path without ``load``)
    against three batches of two worlds in one reused simulation (built with the first object, loaded with each
    batch: batch 1 holds objects 0 and 1, batch 2 swaps object 1 into world 0 and the new object 2 into world 1,
    batch 3 holds one grasp of object 2 and one padding world). On a CUDA device the captured step is replayed
    after each load."""
    spec = load_hand_spec("allegro")
    assets = [box("far"), _shifted_box(), _third_box()]
    q = np.stack([ENCLOSE, PINCH, OPEN, ENCLOSE, PINCH]).astype(np.float32)
    obj = np.array([0, 1, 1, 2, 2])
    loads = []
    original = Simulation.load
    monkeypatch.setattr(Simulation, "load", lambda self, *a, **k: loads.append(len(a[2])) or original(self, *a, **k))
    cfg = replace(CFG, worlds_per_batch=8, worlds_per_batch_cuda=8)
    one = validate_grasps(spec, assets, q, obj, cfg, device, reuse=False)
    assert loads == []
    split = validate_grasps(spec, assets, q, obj, replace(cfg, worlds_per_batch=2, worlds_per_batch_cuda=2), device)
    assert loads == [2, 2, 1]  # one simulation, loaded with each batch
    for key, ref in one.as_dict().items():
        np.testing.assert_array_equal(getattr(split, key), ref, err_msg=key)
    # Every grasp moves its object its own way, so a mixed-up world or object would show; the same grasp (PINCH,
    # rows 1 and 4) on objects 1 and 2 too.
    assert len(np.unique(one.displacement[:, 0])) == 5 and len(np.unique(one.settle_displacement)) == 5


def test_load_needs_the_sdf_collider():
    spec = load_hand_spec("allegro")
    cfg = replace(CFG, collider="mesh")
    hand = hand_arrays_from_spec(spec)
    inputs = [object_inputs(box("far"), cfg)]
    q = np.stack([ENCLOSE]).astype(np.float32)
    sim = Simulation(hand, hand_stage(hand, cfg), inputs, np.zeros(1, np.int64), functional_links(spec, hand), q,
                     cfg, "cpu", None)
    with pytest.raises(SimulationError, match="collider sdf"):
        sim.load(inputs, np.zeros(1, np.int64), q)
