"""The parameter table (parameters.py): domains, their words, and the sampler settings."""

import math

import numpy as np
import pytest

from capacity_scatter import parameters as P
from capacity_scatter.parameters import SamplerSettings, ScatterError


def test_check_converts_and_rejects():
    assert P.SEED.check(3.0) == 3 and isinstance(P.SEED.check(np.int64(3)), int)
    assert P.TOLERANCE.check(np.float32(0.5)) == 0.5
    for bad in (True, "1", 1.5, None, float("inf")):
        with pytest.raises(ScatterError):
            P.SEED.check(bad)
    for bad in ("x", None, float("nan"), True, [1e-3]):
        with pytest.raises(ScatterError):
            P.TOLERANCE.check(bad)
    assert P.MAX_ROUNDS.check(None) is None


@pytest.mark.parametrize("param,inside,outside", [
    (P.SEED, [0, 2 ** 31 - 1], [-1, 2 ** 31, 2 ** 40]),
    (P.TOLERANCE, [1e-300, 0.999999], [0.0, 1.0, 2.0, -1e-4]),
    (P.MAX_ROUNDS, [0, 10000], [-1, 10001]),
    (P.THREADS, [0, 1024], [-1, 1025]),
    (P.CAPACITY, [1e-300, 1e300], [0.0, -1.0]),
    (P.RANDOM_SPIN, [0.0, 1.0], [-1e-9, 1.0 + 1e-9, 5]),
])
def test_domains(param, inside, outside):
    for v in inside:
        assert param.check(v) == v
    for v in outside:
        with pytest.raises(ScatterError, match="must be " + param.domain_text().replace(
                "[", r"\[").replace("(", r"\(").replace(")", r"\)").replace("]", r"\]")):
            param.check(v)


def test_domain_words():
    assert P.SEED.domain_text() == "an integer in [0, 2147483647]"
    assert P.TOLERANCE.domain_text() == "a number in (0, 1)"
    assert P.CAPACITY.domain_text() == "a number > 0"
    assert P.SHARE.domain_text() == "a number >= 0"
    assert P.MAX_ROUNDS.domain_text() == "an integer in [0, 10000], or None for automatic"


def test_blender_limits_stay_inside_open_domains():
    lim = P.TOLERANCE.blender_limits()
    for v in (lim["min"], lim["max"]):
        assert P.TOLERANCE.contains(v)
        assert P.TOLERANCE.contains(float(np.float32(v)))   # as Blender stores it
    assert lim["max"] == float(np.nextafter(np.float32(1), np.float32(0)))
    assert P.SEED.blender_limits() == {"min": 0, "max": 2 ** 31 - 1}
    assert P.SHARE.blender_limits() == {"min": 0.0}
    assert 0 < P.CAPACITY.blender_limits()["min"] < 1e-30


def test_sampler_settings_defaults_and_errors():
    s = SamplerSettings()
    assert (s.seed, s.tolerance, s.max_rounds, s.randomness, s.threads) == (0, 1e-4, None,
                                                                            True, 0)
    with pytest.raises(ScatterError, match=r"tolerance must be a number, not 'x'"):
        SamplerSettings(tolerance="x")
    with pytest.raises(ScatterError, match=r"seed must be an integer in \[0, 2147483647\]"):
        SamplerSettings(seed=2 ** 40)
    with pytest.raises(ScatterError, match=r"seed must be an integer in"):
        SamplerSettings(seed=-1)
    with pytest.raises(ScatterError, match="max_rounds must be an integer in"):
        SamplerSettings(max_rounds=-1)
    with pytest.raises(ScatterError, match="randomness must be True or False"):
        SamplerSettings(randomness=1)
    assert SamplerSettings(max_rounds=0).max_rounds == 0
    assert math.isclose(SamplerSettings(tolerance=0.5).tolerance, 0.5)
