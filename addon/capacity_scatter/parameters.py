# SPDX-License-Identifier: GPL-2.0-or-later
"""Each scatter parameter's domain and meaning, defined once (no bpy).

The panel's properties take their limits, defaults and descriptions from this table; the Python
API and the Blender command line check every value with ``Parameter.check`` before anything is
sampled; the native library enforces the same domains on its option struct
(``check_sampler_options`` in native/src/capi_sampler.cpp), and tests/addon/test_parameters.py
checks that the two agree at every bound.
"""

import math

import numpy as np


class ScatterError(Exception):
    """Bad input or a failed scatter; the scene is unchanged."""


class ScatterCancelled(ScatterError):
    """The scatter was cancelled; the scene is unchanged."""


class Parameter:
    """A number with a domain: ``kind`` int or float, bounds ``lo`` and ``hi`` (None: none),
    ``lo_open``/``hi_open`` for open bounds. ``automatic`` (when not None) says what None means;
    a parameter without it does not accept None."""

    __slots__ = ("name", "kind", "lo", "hi", "lo_open", "hi_open", "default", "automatic",
                 "description")

    def __init__(self, name, kind, lo, hi=None, *, lo_open=False, hi_open=False,
                 default=None, automatic=None, description=""):
        self.name = name
        self.kind = kind
        self.lo = lo
        self.hi = hi
        self.lo_open = lo_open
        self.hi_open = hi_open
        self.default = default
        self.automatic = automatic
        self.description = description

    def domain_text(self):
        """The domain in words: 'an integer in [0, 10000]', 'a number > 0', ..."""
        what = "an integer" if self.kind is int else "a number"
        fmt = "%d" if self.kind is int else "%g"
        if self.hi is None:
            text = ("%s %s " + fmt) % (what, ">" if self.lo_open else ">=", self.lo)
        else:
            text = ("%s in %s" + fmt + ", " + fmt + "%s") % (
                what, "(" if self.lo_open else "[", self.lo, self.hi,
                ")" if self.hi_open else "]")
        if self.automatic is not None:
            text += ", or None for automatic"
        return text

    def contains(self, v):
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            return False
        if self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)):
            return False
        return True

    def check(self, value, label=None):
        """The value as a Python int/float (or None when automatic); raises ScatterError."""
        label = label or self.name
        if value is None:
            if self.automatic is not None:
                return None
            raise ScatterError("%s must be %s, not None" % (label, self.domain_text()))
        if self.kind is int:
            v = _as_int(value, label)
        else:
            v = _as_float(value, label)
        if not self.contains(v):
            raise ScatterError("%s must be %s (got %r)" % (label, self.domain_text(), value))
        return v

    def blender_limits(self):
        """Hard ``min``/``max`` keywords for a bpy property holding this parameter: the closed
        bounds themselves, for open bounds the nearest float32 inside (Blender stores floats in
        single precision)."""
        out = {}
        for key, bound, is_open, toward in (("min", self.lo, self.lo_open, math.inf),
                                            ("max", self.hi, self.hi_open, -math.inf)):
            if bound is None:
                continue
            if self.kind is float and is_open:
                bound = float(np.nextafter(np.float32(bound), np.float32(toward)))
            out[key] = bound
        return out


def _as_int(v, label):
    if isinstance(v, (bool, np.bool_)):
        raise ScatterError("%s must be an integer, not %r" % (label, v))
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)) and math.isfinite(v) and float(v).is_integer():
        return int(v)
    raise ScatterError("%s must be an integer, not %r" % (label, v))


def _as_float(v, label):
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer,
                                                             np.floating)):
        raise ScatterError("%s must be a number, not %r" % (label, v))
    f = float(v)
    if not math.isfinite(f):
        raise ScatterError("%s must be finite, not %r" % (label, v))
    return f


INT32_MAX = 2 ** 31 - 1

# Sampler options (the C ABI's capscatter_sampler_options).
SEED = Parameter(
    "seed", int, 0, INT32_MAX, default=0,
    description="Random seed: the same surface, settings and seed give the same samples")
TOLERANCE = Parameter(
    "tolerance", float, 0.0, 1.0, lo_open=True, hi_open=True, default=1e-4,
    description="Maximum relative capacity error |mass - capacity| / capacity of any sample")
MAX_ROUNDS = Parameter(
    "max_rounds", int, 0, 10000, automatic="12 rounds, or 60 without the randomness "
    "improvement (the rounds then relax to the regular CCVT)",
    description="Cap on the outer rounds of (weights, positions) of the optimization; 0 = no "
                "rounds (the initial layout, solved for exact capacities)")
THREADS = Parameter(
    "threads", int, 0, 1024, default=0,
    description="Worker threads, 0 = all cores; the result does not depend on it")

# Counts.
COUNT = Parameter("count", int, 1, INT32_MAX, default=1000,
                  description="Total number of samples")
GROUP_COUNT = Parameter("count", int, 1, INT32_MAX, default=100,
                        description="Number of samples of this group")

# Capacity groups.
COVERAGE = Parameter(
    "coverage", float, 0.0, 1.0, lo_open=True, default=0.1,
    description="Fraction of the surface's area covered by the footprints of this group's "
                "instances: count = coverage x area / footprint")
SHARE = Parameter("share", float, 0.0, None, default=1.0,
                  description="Share of the total count (relative)")
CAPACITY = Parameter(
    "capacity", float, 0.0, None, lo_open=True, default=1.0,
    description="Relative capacity: the footprint of each sample, as a multiple of the other "
                "groups' (density-weighted area)")
RANDOM_SPIN = Parameter(
    "random_spin", float, 0.0, 1.0, default=1.0,
    description="Random rotation about the normal, as a fraction of a full turn")
SCALE = Parameter("scale", float, 0.0, None, lo_open=True, default=1.0,
                  description="Instance scale (a random value between min and max; 0 would "
                              "hide the instance)")

# Density.
DENSITY_EXPONENT = Parameter("density_exponent", float, 0.0, None, lo_open=True, default=1.0,
                             description="Density = value ^ contrast")
# The library's strength s of the adaptive density (lfs_min / lfs)^(2 s) from the local feature
# size (capscatter_density_lfs); it multiplies the painted density. 0 leaves the density as it is.
DENSITY_FEATURE_SIZE = Parameter(
    "density_feature_size", float, 0.0, 2.0, default=0.0,
    description="Adaptive density from the local feature size: more samples where the surface is "
                "thin or curved, density x (smallest feature size / feature size) ^ (2 x this). "
                "0 = off, 1 = the paper's 1 / lfs^2")

# Viewport: what the viewport shows of a result (viewport.py); renders only when asked.
DISPLAY_PERCENTAGE = Parameter(
    "display_percentage", float, 0.0, 100.0, default=100.0,
    description="Share of the instances the viewport shows, in percent (renders show them all); "
                "the same instances for the same seed")
CAMERA_MARGIN = Parameter(
    "camera_margin", float, 0.0, None, default=0.1,
    description="How far beyond the camera's view camera culling keeps instances, as a fraction "
                "of the view's width and height on each side")
CAMERA_CULLING = (
    ("NONE", "Off", "Show the instances outside the camera's view"),
    ("VIEWPORT", "Viewport", "Hide the instances outside the scene camera's view in the "
                             "viewport (renders show them all)"),
    ("ALWAYS", "Viewport & Render", "Hide the instances outside the scene camera's view in the "
                                    "viewport and in renders"))

SAMPLER_OPTIONS = (SEED, TOLERANCE, MAX_ROUNDS, THREADS)
RANDOMNESS_DEFAULT = True   # the randomness improvement (paper 4.4), as the library's default


class SamplerSettings:
    """The checked sampler options of one run (None: the parameter's default)."""

    __slots__ = ("seed", "tolerance", "max_rounds", "randomness", "threads")

    def __init__(self, seed=0, tolerance=None, max_rounds=None, randomness=None, threads=0):
        self.seed = SEED.check(seed)
        self.tolerance = TOLERANCE.check(TOLERANCE.default if tolerance is None else tolerance)
        self.max_rounds = MAX_ROUNDS.check(max_rounds)
        if randomness is None:
            randomness = RANDOMNESS_DEFAULT
        if not isinstance(randomness, (bool, np.bool_)):
            raise ScatterError("randomness must be True or False, not %r" % (randomness,))
        self.randomness = bool(randomness)
        self.threads = THREADS.check(threads)


class ViewportSettings:
    """The checked viewport options of a result: display percentage, camera culling (one of
    CAMERA_CULLING's names) and its margin (None: the default)."""

    __slots__ = ("percentage", "culling", "margin")

    def __init__(self, percentage=100.0, culling="NONE", margin=None):
        self.percentage = DISPLAY_PERCENTAGE.check(percentage)
        names = [c[0] for c in CAMERA_CULLING]
        if culling not in names:
            raise ScatterError("camera_culling must be one of %s, not %r"
                               % (", ".join(names), culling))
        self.culling = culling
        self.margin = CAMERA_MARGIN.check(CAMERA_MARGIN.default if margin is None else margin)

    @property
    def filters(self):
        """True when the settings hide anything."""
        return self.percentage < 100.0 or self.culling != "NONE"
