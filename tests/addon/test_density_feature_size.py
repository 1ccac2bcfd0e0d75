"""parameters.DENSITY_FEATURE_SIZE through scatter_spec.density_spec (no Blender)."""

import pytest

from capacity_scatter.parameters import DENSITY_FEATURE_SIZE, ScatterError
from capacity_scatter.scatter_spec import density_spec


def test_feature_size_default_is_off_and_values_pass_through():
    assert density_spec(None).feature_size == 0.0 == DENSITY_FEATURE_SIZE.default
    assert density_spec(("VERTEX_GROUP", "g"), feature_size=1.5).feature_size == 1.5


@pytest.mark.parametrize("bad", [-0.1, 2.01, float("nan"), "strong"])
def test_feature_size_outside_the_library_domain_is_refused(bad):
    with pytest.raises(ScatterError, match="density_feature_size must be"):
        density_spec(None, feature_size=bad)
