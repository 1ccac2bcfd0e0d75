"""Groups, counts, share splitting, dict validation and the warm-start adaptation, without
Blender (scatter_spec.py)."""

import sys

import numpy as np
import pytest

from capacity_scatter.parameters import ScatterError
from capacity_scatter.scatter_spec import (GroupSpec, adapt_warm_start, density_spec,
                                           footprints, group_spec, group_specs_from_dicts,
                                           resolve_counts, sample_ids, split_by_share)


def test_no_bpy_imported():
    assert "bpy" not in sys.modules


def _resolve(value, label):
    """Stands in for api.resolve_instance: names are their own instances."""
    if value is None:
        raise ScatterError("%s has no object or collection to instance" % label)
    return value


def specs(*dicts):
    return group_specs_from_dicts(list(dicts), _resolve)


@pytest.mark.parametrize("total,shares,expect", [
    (301, [2, 1], [201, 100]),
    (10, [1, 1, 1], [4, 3, 3]),            # the remainder goes to the earlier tie
    (7, [0, 1], [0, 7]),
    (5, [0.2, 0.3, 0.5], [1, 2, 2]),        # largest remainders: 1.5 and 2.5 over 1.0
    (1000003, [1e-9, 1.0], [0, 1000003]),
])
def test_split_by_share(total, shares, expect):
    got = split_by_share(total, shares)
    assert got == expect and sum(got) == total


def test_split_by_share_is_proportional_within_one():
    rng = np.random.default_rng(3)
    for _ in range(200):
        shares = rng.random(rng.integers(1, 8)) + 1e-3
        total = int(rng.integers(1, 10 ** 6))
        got = np.array(split_by_share(total, shares))
        assert got.sum() == total
        assert np.all(np.abs(got - total * shares / shares.sum()) < 1.0)


def test_counts_from_groups_and_total():
    assert resolve_counts(None, specs(dict(instance="a", count=3),
                                      dict(instance="b", count=4))) == [3, 4]
    assert resolve_counts(301, specs(dict(instance="a", share=2.0),
                                     dict(instance="b", share=1.0))) == [201, 100]
    # Fixed counts first, the rest split by share among the others.
    assert resolve_counts(100, specs(dict(instance="a", count=40), dict(instance="b"),
                                     dict(instance="c", share=2.0))) == [40, 20, 40]
    assert resolve_counts(7, specs(dict(instance="a", count=7.0))) == [7]


@pytest.mark.parametrize("total,groups,message", [
    (100, [dict(count=30), dict(count=30)], "do not add up"),
    (10, [dict(count=10), dict()], "do not add up"),
    (None, [dict()], "no count"),
    (0, [dict()], r"count must be an integer in \[1, 2147483647\]"),
    (None, [dict(count=10), dict(count=0)], "is empty: its count is 0"),
    (3, [dict(share=100.0), dict(share=0.001)], "rounds to 0 samples"),
    (10, [dict(share=0.0), dict(share=0.0)], "shares .* are all 0"),
    (10, [dict(share=-1.0)], "share must be a number >= 0"),
    (10, [dict(capacity=0.0)], "capacity must be a number > 0"),
    (10, [dict(capacity="x")], "capacity must be a number, not 'x'"),
    (10, [dict(capacity=float("nan"))], "capacity must be finite"),
    (10, [dict(random_spin=5)], r"random_spin must be a number in \[0, 1\]"),
    (10, [dict(scale=-1)], "scale_min must be a number > 0"),
    (10, [dict(scale=(1, -2))], "scale_max must be a number > 0"),
    (10, [dict(scale=0.0)], "scale_min must be a number > 0"),
    (10, [dict(scale=(1, 2, 3))], r"scale must be a number or \(min, max\)"),
    (10, [dict(align_to_normal="yes")], "align_to_normal must be True or False"),
    (10, [dict(count=2.5)], "count must be an integer, not 2.5"),
    (None, [dict(count=2 ** 31)], r"count must be an integer in \[1, 2147483647\]"),
    (None, [dict(count=2 ** 30), dict(count=2 ** 30)], "more than 2147483647"),
    ("x", [dict()], "count must be an integer, not 'x'"),
])
def test_bad_groups_and_counts(total, groups, message):
    with pytest.raises(ScatterError, match=message):
        resolve_counts(total, specs(*[dict(instance="o", **g) for g in groups]))


def test_group_dicts():
    with pytest.raises(ScatterError, match="unknown keys"):
        specs(dict(instance="a", colour=1))
    with pytest.raises(ScatterError, match="group 1 must be a dict"):
        specs(dict(instance="a"), "b")
    with pytest.raises(ScatterError, match="groups is empty"):
        group_specs_from_dicts([], _resolve)
    with pytest.raises(ScatterError, match="group 0 \\('rock'\\) has no object"):
        specs(dict(name="rock"))
    one = group_specs_from_dicts(dict(instance="a", scale=(0.5, 2), name="big"), _resolve)
    assert len(one) == 1 and (one[0].name, one[0].scale_min, one[0].scale_max) == ("big", 0.5, 2)
    points = group_specs_from_dicts(None, _resolve)
    assert len(points) == 1 and points[0].instance is None
    g = group_spec(dict(instance="a", scale=3, scale_max=4), 0, _resolve)
    assert (g.scale_min, g.scale_max, g.name) == (3, 4, "group 0")


def test_density_spec():
    d = density_spec(("vertex_group", "w"), "R", 2.0, True)
    assert (d.source, d.name, d.channel, d.exponent, d.invert) == ("VERTEX_GROUP", "w", "R",
                                                                   2.0, True)
    assert density_spec(("COLOR_ATTRIBUTE", "c")).source == "COLOR"
    assert density_spec(None).source == "NONE"
    for bad, message in [("weights", "density must be None"),
                         (("UV", "x"), "density kind must be"),
                         ]:
        with pytest.raises(ScatterError, match=message):
            density_spec(bad)
    with pytest.raises(ScatterError, match="density_channel must be one of"):
        density_spec(None, "Q")
    with pytest.raises(ScatterError, match="density_exponent must be a number > 0"):
        density_spec(None, "VALUE", 0.0)
    with pytest.raises(ScatterError, match="density_invert must be True or False"):
        density_spec(None, "VALUE", 1.0, "no")


def _square():
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float64)
    t = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    return v, t, np.array([0.5, 0.5])


def _old(n_per_group, with_ids=True, with_weights=True):
    rng = np.random.default_rng(0)
    groups = np.concatenate([np.full(c, k, np.int32) for k, c in enumerate(n_per_group)])
    groups = groups[::-1].copy()   # stored out of group order
    n = len(groups)
    old = {"positions": np.c_[rng.random((n, 2)), np.zeros(n)], "group": groups}
    if with_ids:
        old["id"] = (np.arange(n) * 3 + 5).astype(np.int32)
    if with_weights:
        old["weight"] = rng.random(n).astype(np.float32)
    return old


def test_warm_start_same_counts_keeps_everything_in_group_order():
    v, t, m = _square()
    old = _old([3, 2])
    w = adapt_warm_start(old, [3, 2], v, t, m, seed=1)
    order = np.argsort(old["group"], kind="stable")
    assert w["groups"].tolist() == [0, 0, 0, 1, 1]
    assert np.array_equal(w["positions"], old["positions"][order])
    assert np.array_equal(w["ids"], old["id"][order])
    assert np.array_equal(w["weights"], old["weight"][order].astype(np.float64))
    assert sample_ids(w, w["groups"]).tolist() == w["ids"].tolist()


def test_warm_start_changed_counts_keeps_first_and_fills_by_mass():
    v, t, m = _square()
    old = _old([3, 2])
    w = adapt_warm_start(old, [2, 4], v, t, m, seed=7)
    assert w["groups"].tolist() == [0, 0, 1, 1, 1, 1]
    assert w["weights"] is None
    kept0 = np.nonzero(old["group"] == 0)[0][:2]
    kept1 = np.nonzero(old["group"] == 1)[0]
    assert np.array_equal(w["positions"][:2], old["positions"][kept0])
    assert np.array_equal(w["positions"][2:4], old["positions"][kept1])
    assert w["ids"][:4].tolist() == old["id"][np.r_[kept0, kept1]].tolist()
    assert len(set(w["ids"].tolist())) == 6 and w["ids"][4:].min() > old["id"].max()
    new = w["positions"][4:]
    assert np.all((new >= 0) & (new <= 1)) and np.all(new[:, 2] == 0)
    again = adapt_warm_start(old, [2, 4], v, t, m, seed=7)
    assert np.array_equal(again["positions"], w["positions"])
    other = adapt_warm_start(old, [2, 4], v, t, m, seed=8)
    assert not np.array_equal(other["positions"][4:], new)


def test_warm_start_fills_only_triangles_with_mass():
    v, t, _ = _square()
    w = adapt_warm_start(_old([1], with_ids=False, with_weights=False), [200], v, t,
                         np.array([1.0, 0.0]), seed=2)
    p = w["positions"][1:]
    assert np.all(p[:, 0] >= p[:, 1] - 1e-12)      # all in triangle (0, 1, 2): x >= y
    assert w["ids"].tolist() == list(range(200))


def test_sample_ids_fall_back_to_order():
    groups = np.array([0, 0, 1], np.int32)
    assert sample_ids(None, groups).tolist() == [0, 1, 2]
    warm = {"groups": np.array([0, 1, 1]), "ids": np.array([9, 8, 7])}
    assert sample_ids(warm, groups).tolist() == [0, 1, 2]
    warm["groups"] = groups
    assert sample_ids(warm, groups).tolist() == [9, 8, 7]


def test_footprints():
    caps = np.array([1.0, 1.0, 4.0, 2.0, 2.0])
    dens = np.array([1.0, 0.25, 1.0, 1.0, 1e-9])
    groups = np.array([0, 0, 0, 1, 1])
    f = footprints(caps, dens, groups, 2, density_max=1.0)
    area0 = np.array([1.0, 4.0, 4.0])
    assert np.allclose(f[:3], np.sqrt(area0 / area0.mean()))
    area1 = np.array([2.0, 2.0 / 1e-3])             # the density is floored at 1e-3 of its max
    assert np.allclose(f[3:], np.sqrt(area1 / area1.mean()))


def test_group_spec_defaults_come_from_the_parameter_table():
    from capacity_scatter import parameters as P
    g = GroupSpec()
    assert (g.share, g.capacity, g.random_spin, g.scale_min) == (
        P.SHARE.default, P.CAPACITY.default, P.RANDOM_SPIN.default, P.SCALE.default)
