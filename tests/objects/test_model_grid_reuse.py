"""A grid derived from the base mesh's grid (SDF scaled by the scale factor) matches a grid built at that scale."""

import numpy as np

from adfg_warp.objects.generators import generate
from adfg_warp.objects.model import ObjectModel
from adfg_warp.synthesis.pipeline import GridCache


def test_scaled_grid_equals_built_grid():
    base = generate("spray_bottle", 3)
    large = base.scaled(0.27)
    cache = GridCache(24, "cpu")
    cache.add(base)
    reused = ObjectModel.build([large], "cpu", sdf_res=24, sdf_grids=cache.lookup([large]))
    built = ObjectModel.build([large], "cpu", sdf_res=24)
    v_reused, o_reused, c_reused = reused.grid_of(0)
    v_built, o_built, c_built = built.grid_of(0)
    np.testing.assert_allclose(o_reused, o_built, atol=1e-6)
    assert abs(c_reused - c_built) < 1e-7
    np.testing.assert_allclose(v_reused, v_built, atol=2e-5)  # float32 rounding of the factor
    assert cache.lookup([generate("drill", 0)]) == [None]
