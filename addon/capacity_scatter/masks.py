# SPDX-License-Identifier: GPL-2.0-or-later
"""Density masks and exclusion: their parameters, defined once for the panel and the API (the
library, capscatter_mask_evaluate and capscatter_exclusion_refine, computes them and enforces
the same domains: tests/addon/test_masks.py), and the image lookup.

A mask is a factor in [0, 1] that multiplies the density (masks multiply with each other, with
the painted density and with the Adaptive factor):

  SLOPE      per face: the angle in degrees between the face's normal and world up (+Z),
             1 for an angle in [min, max], falling linearly to 0 over ``falloff`` degrees
             outside (0 = a hard cut). A face has one normal, so the cut follows the faces
             exactly.
  ALTITUDE   per vertex: the world Z of the vertex, 1 in [min, max], falling linearly to 0 over
             ``falloff`` (scene units) outside; linear over each triangle in between.
  PROXIMITY  per vertex: the distance d to the evaluated geometry of chosen objects (mesh
             faces, edges and points; curves as their evaluated edges). AVOID: 0 within
             ``distance``, rising linearly to 1 at distance + falloff; ATTRACT: the opposite
             (1 within ``distance``, 0 beyond distance + falloff).

Exclusion (zero density within ``distance`` of chosen objects) is exact, not a mask of vertex
values: the library refines the triangles meeting the zone's boundary until their edges are at
most ``tolerance`` and zeroes the density so that no triangle keeping density comes within
``distance`` of the objects (capscatter_exclusion_refine); the density is lowered only in a band
[distance, distance + 2 tolerance]. The automatic tolerance is a tenth of the samples' mean
spacing sqrt(2 A / (sqrt(3) n)) (A: the surface's area, n: the count).

Densities per corner: a source or mask on faces or corners can differ between the faces around
a vertex; the library (capscatter_split_corners) gives each such vertex one copy per distinct
value, so the sampler's per-vertex linear density reproduces the per-corner values exactly.
"""

import math

import numpy as np

from .parameters import Parameter, ScatterError

MASK_KINDS = ("SLOPE", "ALTITUDE", "PROXIMITY")
PROXIMITY_MODES = ("AVOID", "ATTRACT")

SLOPE_MIN = Parameter("slope min", float, 0.0, 180.0, default=0.0,
                      description="Smallest slope kept (degrees between the face normal and "
                                  "world up)")
SLOPE_MAX = Parameter("slope max", float, 0.0, 180.0, default=30.0,
                      description="Largest slope kept (degrees between the face normal and "
                                  "world up)")
SLOPE_FALLOFF = Parameter("slope falloff", float, 0.0, 180.0, default=0.0,
                          description="Degrees over which the mask falls from 1 to 0 outside "
                                      "[min, max] (0 = a hard cut)")
ALTITUDE_MIN = Parameter("altitude min", float, -1e12, 1e12, default=0.0,
                         description="Lowest world Z kept")
ALTITUDE_MAX = Parameter("altitude max", float, -1e12, 1e12, default=1.0,
                         description="Highest world Z kept")
ALTITUDE_FALLOFF = Parameter("altitude falloff", float, 0.0, 1e12, default=0.0,
                             description="Height over which the mask falls from 1 to 0 outside "
                                         "[min, max] (0 = a hard cut)")
PROXIMITY_DISTANCE = Parameter("proximity distance", float, 0.0, 1e12, default=1.0,
                               description="Avoid: no density within this distance of the "
                                           "objects; Attract: full density within it")
PROXIMITY_FALLOFF = Parameter("proximity falloff", float, 0.0, 1e12, default=1.0,
                              description="Distance over which the mask goes between 0 and 1 "
                                          "beyond Distance")
EXCLUSION_DISTANCE = Parameter("exclusion distance", float, 0.0, 1e12, default=0.5,
                               description="No sample and no cell mass within this distance of "
                                           "the excluded objects (exact)")
EXCLUSION_TOLERANCE = Parameter(
    "exclusion tolerance", float, 0.0, 1e12, lo_open=True,
    automatic="a tenth of the mean spacing of the samples",
    description="Longest triangle edge at the zone's boundary: the density is lowered only "
                "between Distance and Distance + 2 x this")


class MaskSpec:
    """One checked mask: ``kind`` in MASK_KINDS, ``lo``/``hi``/``falloff`` (SLOPE, ALTITUDE),
    ``objects``/``mode``/``distance``/``falloff`` (PROXIMITY)."""

    __slots__ = ("kind", "lo", "hi", "falloff", "objects", "mode", "distance", "collection")

    def __init__(self, kind, lo=0.0, hi=0.0, falloff=0.0, objects=(), mode="AVOID",
                 distance=0.0):
        self.kind = kind
        self.lo = lo
        self.hi = hi
        self.falloff = falloff
        self.objects = tuple(objects)
        self.mode = mode
        self.distance = distance
        self.collection = None   # the collection the objects came from, if one was given

    def key(self):
        """A plain value that changes with any setting (for the out-of-date check)."""
        return (self.kind, self.lo, self.hi, self.falloff, self.mode, self.distance,
                tuple(getattr(o, "name", o) for o in self.objects))


class ExclusionSpec:
    """Checked exclusion: ``objects`` (resolved), ``distance``, ``tolerance`` (None: automatic)."""

    __slots__ = ("objects", "distance", "tolerance", "collection")

    def __init__(self, objects, distance, tolerance=None):
        self.objects = tuple(objects)
        self.distance = distance
        self.tolerance = tolerance
        self.collection = None   # the collection the objects came from, if one was given

    def key(self):
        return (tuple(getattr(o, "name", o) for o in self.objects), self.distance,
                self.tolerance)


def _objects(value, label, resolve):
    if value is None:
        raise ScatterError("%s needs objects" % label)
    items = list(resolve(value, label))
    if not items:
        raise ScatterError("%s: no objects given" % label)
    return items


def mask_spec_from_dict(d, resolve_objects):
    """A MaskSpec from the API's dict(kind=..., ...); ``resolve_objects(value, label)`` turns
    PROXIMITY's ``objects`` (objects, a collection, names) into a list. Raises ScatterError."""
    if not isinstance(d, dict):
        raise ScatterError("a mask must be a dict, not %s" % type(d).__name__)
    kind = str(d.get("kind", "")).upper()
    label = "%s mask" % kind.lower()
    allowed = {"SLOPE": {"min", "max", "falloff"}, "ALTITUDE": {"min", "max", "falloff"},
               "PROXIMITY": {"objects", "mode", "distance", "falloff"}}.get(kind)
    if allowed is None:
        raise ScatterError("mask kind must be one of %s, not %r"
                           % (", ".join(MASK_KINDS), d.get("kind")))
    unknown = set(d) - allowed - {"kind"}
    if unknown:
        raise ScatterError("%s: unknown keys %s" % (label, ", ".join(sorted(unknown))))
    if kind == "PROXIMITY":
        mode = str(d.get("mode", "AVOID")).upper()
        if mode not in PROXIMITY_MODES:
            raise ScatterError("proximity mask: mode must be 'AVOID' or 'ATTRACT', not %r"
                               % (d.get("mode"),))
        return MaskSpec(kind, objects=_objects(d.get("objects"), label, resolve_objects),
                        mode=mode,
                        distance=PROXIMITY_DISTANCE.check(
                            d.get("distance", PROXIMITY_DISTANCE.default)),
                        falloff=PROXIMITY_FALLOFF.check(
                            d.get("falloff", PROXIMITY_FALLOFF.default)))
    lo_p, hi_p, fall_p = ((SLOPE_MIN, SLOPE_MAX, SLOPE_FALLOFF) if kind == "SLOPE"
                          else (ALTITUDE_MIN, ALTITUDE_MAX, ALTITUDE_FALLOFF))
    lo = lo_p.check(d.get("min", lo_p.default))
    hi = hi_p.check(d.get("max", hi_p.default))
    if lo > hi:
        raise ScatterError("%s: min (%g) is above max (%g)" % (label, lo, hi))
    return MaskSpec(kind, lo=lo, hi=hi, falloff=fall_p.check(d.get("falloff", fall_p.default)))


def exclusion_spec(objects, distance, tolerance, resolve_objects):
    """The API's exclusion arguments as an ExclusionSpec (None when ``objects`` is None)."""
    if objects is None:
        return None
    return ExclusionSpec(_objects(objects, "exclusion", resolve_objects),
                         EXCLUSION_DISTANCE.check(distance),
                         EXCLUSION_TOLERANCE.check(tolerance))


def automatic_tolerance(area, count):
    """A tenth of the mean hexagonal spacing of ``count`` samples on ``area``."""
    return 0.1 * math.sqrt(2.0 * area / (math.sqrt(3.0) * max(int(count), 1)))


# ------------------------------------------------------------------------------------------
# Image lookup
# ------------------------------------------------------------------------------------------

def sample_image(pixels, uv, channel):
    """Bilinear lookup with repeat of an image (h x w x 4 float) at uv (n x 2), pixel centres at
    ((i + 0.5) / w, (j + 0.5) / h) as Blender's Image Texture node (Linear, Repeat); the value
    is max(R, G, B) for 'VALUE', else the channel."""
    h, w = pixels.shape[:2]
    if channel == "VALUE":
        img = pixels[:, :, :3].max(axis=2)
    else:
        img = pixels[:, :, "RGBA".index(channel)]
    x = np.asarray(uv[:, 0], np.float64) * w - 0.5
    y = np.asarray(uv[:, 1], np.float64) * h - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = x - x0, y - y0
    i0, j0 = x0.astype(np.int64) % w, y0.astype(np.int64) % h
    i1, j1 = (i0 + 1) % w, (j0 + 1) % h
    return ((1 - fx) * (1 - fy) * img[j0, i0] + fx * (1 - fy) * img[j0, i1]
            + (1 - fx) * fy * img[j1, i0] + fx * fy * img[j1, i1]).astype(np.float64)
