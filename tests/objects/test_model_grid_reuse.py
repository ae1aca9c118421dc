"""An object model built from its base (samples, COM, SDF scaled by the scale factor) matches one built directly."""

import numpy as np
import pytest

from adfg_warp.errors import AssetError
from adfg_warp.objects.generators import generate
from adfg_warp.objects.model import ObjectModel


def test_scaled_base_equals_direct_build():
    base = generate("spray_bottle", 3)
    large = base.scaled(0.27)
    kw = dict(point_count=256, sdf_res=24, affordance_point_count=64)
    derived = ObjectModel.build([large], "cpu", bases=[ObjectModel.base_of(base, "cpu", **kw)], **kw)
    direct = ObjectModel.build([large], "cpu", **kw)
    n = 24**3
    np.testing.assert_allclose(derived.sdf_values.numpy()[:n], direct.sdf_values.numpy()[:n], atol=2e-5)
    np.testing.assert_allclose(derived.host["sdf_origin"], direct.host["sdf_origin"], atol=1e-6)
    np.testing.assert_allclose(derived.host["com"], direct.host["com"], atol=1e-6)
    # The same samples: same stream, relative face areas and barycentric draws do not depend on the scale.
    np.testing.assert_allclose(derived.points.numpy(), direct.points.numpy(), atol=1e-6)
    np.testing.assert_array_equal(derived.point_label.numpy(), direct.point_label.numpy())
    np.testing.assert_allclose(derived.func_points.numpy(), direct.func_points.numpy(), atol=1e-6)
    np.testing.assert_allclose(derived.grasp_points.numpy(), direct.grasp_points.numpy(), atol=1e-6)
    np.testing.assert_array_equal(derived.cell_offsets.numpy(), direct.cell_offsets.numpy())


def test_base_must_match_asset_and_settings():
    base = generate("drill", 0)
    b = ObjectModel.base_of(base, "cpu", point_count=64, sdf_res=8)
    with pytest.raises(AssetError, match="base 'drill"):
        ObjectModel.build([generate("stapler", 0)], "cpu", point_count=64, sdf_res=8, bases=[b])
    with pytest.raises(AssetError, match="was built with"):
        ObjectModel.build([base.scaled(0.2)], "cpu", point_count=32, sdf_res=8, bases=[b])
