"""Coverage instead of count, and capacities from the instances' footprints, without Blender
(scatter_spec.py, parameters.py)."""

import sys

import pytest

from capacity_scatter.parameters import COVERAGE, ScatterError
from capacity_scatter.scatter_spec import (GroupSpec, coverage_counts, footprint_area,
                                           group_capacities, group_specs_from_dicts,
                                           resolve_counts)


def test_no_bpy_imported():
    assert "bpy" not in sys.modules


def test_footprint_is_the_projected_box_times_the_mean_squared_scale():
    assert footprint_area([(1.0, 1.0)], 1.0, 1.0) == 1.0
    assert footprint_area([(2.0, 0.5)], 2.0, 2.0) == pytest.approx(4.0)
    # Scale uniform in [1, 2]: E[s^2] = (1 + 2 + 4) / 3.
    assert footprint_area([(1.0, 1.0)], 1.0, 2.0) == pytest.approx(7.0 / 3.0)
    # A collection: the mean over its objects (picked at random).
    assert footprint_area([(1.0, 1.0), (3.0, 1.0)], 1.0, 1.0) == pytest.approx(2.0)
    assert footprint_area([(0.0, 1.0)], 1.0, 1.0) == 0.0
    assert footprint_area([], 1.0, 1.0) == 0.0


def spec(name, footprint=1.0, **kw):
    return GroupSpec(name=name, instance=name, footprint=footprint, **kw)


def test_half_coverage_of_100_square_metres_with_1_square_metre_footprints_is_50():
    assert resolve_counts(None, [spec("rock", coverage=0.5)], area=100.0) == [50]


def test_mixed_groups_coverage_count_and_share():
    specs = [spec("small", coverage=0.2), spec("big", footprint=4.0, coverage=0.2),
             spec("fixed", count=7), spec("rest")]
    assert resolve_counts(40, specs, area=100.0) == [20, 5, 7, 8]
    assert coverage_counts(specs, 100.0) == {0: 20, 1: 5}
    # Nearest integer: 0.3 * 10 / 4 = 0.75 -> 1, 0.5 * 9 / 4 = 1.125 -> 1.
    assert resolve_counts(None, [spec("a", footprint=4.0, coverage=0.3)], area=10.0) == [1]
    assert resolve_counts(None, [spec("a", footprint=4.0, coverage=0.5)], area=9.0) == [1]


def test_capacities_from_footprints_beside_given_values():
    specs = [spec("small", capacity_from_footprint=True),
             spec("big", footprint=4.0, capacity_from_footprint=True),
             spec("plain", capacity=2.5)]
    assert group_capacities(specs) == [1.0, 4.0, 2.5]


@pytest.mark.parametrize("specs, area, message", [
    ([spec("a", coverage=0.6), spec("b", coverage=0.5)], 100.0, "add up to 1.1"),
    ([spec("a", coverage=0.5, count=3)], 100.0, "both a count and a coverage"),
    ([GroupSpec(name="a", coverage=0.5)], 100.0, "needs an instance"),
    ([spec("a", footprint=0.0, coverage=0.5)], 100.0, "no footprint"),
    ([spec("a", coverage=0.001)], 100.0, "gives no instance"),
    ([spec("a", coverage=0.0)], 100.0, "coverage must be"),
    ([spec("a", coverage=1.5)], 100.0, "coverage must be"),
    ([spec("a", coverage=0.5)], None, "needs the surface's area"),
])
def test_bad_coverages_are_refused(specs, area, message):
    with pytest.raises(ScatterError, match=message):
        resolve_counts(None, specs, area=area)


def test_flat_footprint_as_capacity_is_refused():
    with pytest.raises(ScatterError, match="no footprint"):
        group_capacities([spec("a", footprint=0.0, capacity_from_footprint=True)])


def test_api_dicts_a_coverage_takes_its_capacity_from_the_footprint_unless_given():
    a, b, c = group_specs_from_dicts(
        [dict(instance="a", coverage=0.3), dict(instance="b", coverage=0.3, capacity=2.0),
         dict(instance="c", count=5, capacity="footprint")], lambda v, label: v)
    assert a.capacity_from_footprint and a.coverage == 0.3
    assert not b.capacity_from_footprint and b.capacity == 2.0
    assert c.capacity_from_footprint and c.count == 5


def test_coverage_domain_is_open_at_0_and_closed_at_1():
    assert COVERAGE.contains(1.0) and not COVERAGE.contains(0.0)
    assert COVERAGE.blender_limits()["max"] == 1.0 and COVERAGE.blender_limits()["min"] > 0.0
