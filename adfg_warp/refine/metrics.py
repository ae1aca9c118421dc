"""Synthesis metrics and filters of given grasps, by the synthesis code itself (no optimization step).

:func:`grasp_records` builds the batch's :class:`~adfg_warp.synthesis.context.SynthContext`, evaluates the energy's
forward kinematics at the given ``q`` (an :class:`~adfg_warp.synthesis.optimize.AdamProgram` that takes no step) and
hands it to ``synthesis/batch.py``'s ``_records``: the same d_g, d_f, d_ip, d_sp, loss terms and filter bits that a
synthesized grasp gets.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from adfg_warp.objects.asset import ObjectAsset


def grasp_records(spec, objects: Sequence[ObjectAsset], sizes: Sequence[float], q: np.ndarray,
                  grasp_entry: np.ndarray, finger: np.ndarray, option: np.ndarray, config: dict, device: str, *,
                  seed: int = 0) -> dict[str, np.ndarray]:
    """The ``/grasps`` record arrays of grasps ``q [B, 9 + dof]``: grasp ``b`` holds entry ``grasp_entry[b]``, the
    stored (unscaled) object ``objects[e]`` at OBB extent ``sizes[e]`` [m], as synthesis scales it
    (``ObjectAsset.scaled``, samples and SDF derived from the unscaled base); functional finger ``finger [B]`` and
    GF option ``option [B]`` (it picks the opposition patch); ``config``: the dataset's synthesis config, merged.
    ``seed``: the hand model's surface-sample seed (``synth --seed``; ``d_ip_surface`` depends on it)."""
    from adfg_warp.hands.model import HandModel
    from adfg_warp.synthesis.batch import _records
    from adfg_warp.synthesis.context import SynthContext
    from adfg_warp.synthesis.init import InitialGrasps
    from adfg_warp.synthesis.optimize import AdamProgram, OptimizeResult
    from adfg_warp.synthesis.pipeline import BaseCache

    q = np.asarray(q, np.float32)
    entry = np.asarray(grasp_entry, np.int32)
    finger, option = np.asarray(finger, np.int32), np.asarray(option, np.int32)
    hand = HandModel.from_spec(spec, device, seed=seed)
    bases = BaseCache(config, device)  # the samples and SDF grids synthesis derives every scale from
    for base in objects:
        bases.add(base)
    assets = [base.scaled(float(size)) for base, size in zip(objects, sizes, strict=True)]
    ctx = SynthContext.build(hand, spec, assets, config, device, bases=bases.lookup(assets))
    program = AdamProgram(ctx, q, entry, finger, option)
    batch = program.final_batch()
    result = OptimizeResult(program.q, program.energy, batch, np.ones(len(q), bool))
    return _records(ctx, InitialGrasps(q, finger, option), result)
