# SPDX-License-Identifier: GPL-2.0-or-later
"""What a scatter asks for, without bpy: capacity groups, their sample counts, the warm start
adapted to new counts, and the per-sample ids and footprints of a result.

The Blender side (api.py) resolves instance names into objects through the ``resolve_instance``
callable it passes in; everything else here works on plain Python values and numpy arrays, and
is tested by plain pytest (tests/addon/).
"""

import math

import numpy as np

from .parameters import (CAPACITY, COUNT, COVERAGE, DENSITY_EXPONENT, DENSITY_FEATURE_SIZE,
                         GROUP_COUNT, INT32_MAX, RANDOM_SPIN, SCALE, SHARE, ScatterError, _as_int)


class GroupSpec:
    """One capacity group: what to instance, how many samples (``count``; or ``coverage``, the
    fraction of the surface its footprints cover; or None for a share of the total), its
    relative capacity (``capacity``, or its footprint when ``capacity_from_footprint``), and how
    its instances are placed. ``footprint`` is the area of one instance (footprint_area), set
    by the caller when the group has an instance. Values are taken as given; ``check_groups``
    checks them against their domains (parameters.py)."""

    __slots__ = ("name", "instance", "count", "coverage", "share", "capacity",
                 "capacity_from_footprint", "footprint", "align_to_normal", "random_spin",
                 "scale_min", "scale_max", "scale_to_footprint")

    def __init__(self, name="", instance=None, count=None, share=SHARE.default,
                 capacity=CAPACITY.default, align_to_normal=True,
                 random_spin=RANDOM_SPIN.default, scale_min=SCALE.default,
                 scale_max=SCALE.default, scale_to_footprint=False, coverage=None,
                 capacity_from_footprint=False, footprint=None):
        self.name = name
        self.instance = instance
        self.count = count
        self.coverage = coverage
        self.share = share
        self.capacity = capacity
        self.capacity_from_footprint = capacity_from_footprint
        self.footprint = footprint
        self.align_to_normal = align_to_normal
        self.random_spin = random_spin
        self.scale_min = scale_min
        self.scale_max = scale_max
        self.scale_to_footprint = scale_to_footprint


GROUP_KEYS = frozenset({"name", "instance", "count", "coverage", "share", "capacity",
                        "align_to_normal", "random_spin", "scale_min", "scale_max",
                        "scale_to_footprint", "scale"})
FOOTPRINT = "footprint"   # the API's capacity value meaning "the instance's footprint"


def _no_instance(value, label):
    if value is not None:
        raise ScatterError("%s: instances need Blender" % label)
    return None


def group_spec(d, k, resolve_instance=_no_instance):
    """Group ``k`` of the API from its dict (see api.scatter); ``resolve_instance(value,
    label)`` turns its instance into an object or collection. Raises ScatterError."""
    if not isinstance(d, dict):
        raise ScatterError("group %d must be a dict, not %s" % (k, type(d).__name__))
    unknown = set(d) - GROUP_KEYS
    if unknown:
        raise ScatterError("group %d: unknown keys %s (known: %s)"
                           % (k, sorted(unknown), ", ".join(sorted(GROUP_KEYS))))
    name = str(d.get("name") or "group %d" % k)
    scale = d.get("scale", SCALE.default)
    if isinstance(scale, (tuple, list)):
        if len(scale) != 2:
            raise ScatterError("group %d ('%s') scale must be a number or (min, max), not %r"
                               % (k, name, scale))
        smin, smax = scale
    else:
        smin = smax = scale
    # A group given by its coverage is sized by its footprint unless it says otherwise.
    capacity = d.get("capacity", FOOTPRINT if d.get("coverage") is not None
                     else CAPACITY.default)
    from_footprint = isinstance(capacity, str) and capacity.lower() == FOOTPRINT
    return GroupSpec(
        name=name, instance=resolve_instance(d.get("instance"), "group %d ('%s')" % (k, name)),
        count=d.get("count"), coverage=d.get("coverage"), share=d.get("share", SHARE.default),
        capacity=CAPACITY.default if from_footprint else capacity,
        capacity_from_footprint=from_footprint,
        align_to_normal=d.get("align_to_normal", True),
        random_spin=d.get("random_spin", RANDOM_SPIN.default),
        scale_min=d.get("scale_min", smin), scale_max=d.get("scale_max", smax),
        scale_to_footprint=d.get("scale_to_footprint", False))


def check_groups(specs):
    """Check every group's values against their domains, in place (ints and floats after).
    Raises ScatterError naming the group."""
    for k, s in enumerate(specs):
        label = "group %d ('%s')" % (k, s.name)
        if s.count is not None:
            s.count = _as_int(s.count, label + " count")
            if s.count < 1:
                raise ScatterError("%s is empty: its count is %d, every group needs at least 1 "
                                   "sample" % (label, s.count))
            s.count = GROUP_COUNT.check(s.count, label + " count")
        if s.coverage is not None:
            if s.count is not None:
                raise ScatterError("%s gives both a count and a coverage: give one" % label)
            s.coverage = COVERAGE.check(s.coverage, label + " coverage")
        s.share = SHARE.check(s.share, label + " share")
        s.capacity = CAPACITY.check(s.capacity, label + " capacity")
        s.random_spin = RANDOM_SPIN.check(s.random_spin, label + " random_spin")
        s.scale_min = SCALE.check(s.scale_min, label + " scale_min")
        s.scale_max = SCALE.check(s.scale_max, label + " scale_max")
        s.capacity_from_footprint = _as_bool(s.capacity_from_footprint,
                                             label + " capacity_from_footprint")
        s.align_to_normal = _as_bool(s.align_to_normal, label + " align_to_normal")
        s.scale_to_footprint = _as_bool(s.scale_to_footprint, label + " scale_to_footprint")


def _as_bool(v, label):
    if not isinstance(v, (bool, np.bool_)):
        raise ScatterError("%s must be True or False, not %r" % (label, v))
    return bool(v)


def group_specs_from_dicts(groups, resolve_instance=_no_instance):
    """The API's ``groups`` (None, a dict or a list of dicts) as GroupSpecs. None is one group
    of points without instances."""
    if groups is None:
        return [GroupSpec(name="points")]
    if isinstance(groups, dict):
        groups = [groups]
    groups = list(groups)
    if not groups:
        raise ScatterError("groups is empty: give at least one group (or groups=None)")
    return [group_spec(g, k, resolve_instance) for k, g in enumerate(groups)]


def resolve_counts(total, specs, area=None):
    """Per-group sample counts: the groups' own counts, the counts their coverages give on a
    surface of ``area`` (coverage_counts), the rest of ``total`` split by share.

    Inputs: total (None when every group has a count or a coverage), specs (GroupSpec list,
    checked here by check_groups), area (the surfaces' world area; needed only for coverages).
    Output: a list of ints >= 1 summing to total. Raises ScatterError."""
    check_groups(specs)
    given = [s.count for s in specs]
    for k, c in coverage_counts(specs, area).items():
        given[k] = c
    free = [k for k, c in enumerate(given) if c is None]
    fixed = sum(c for c in given if c is not None)
    if total is None:
        if free:
            raise ScatterError("no total count given and group(s) %s have no count"
                               % ", ".join("'%s'" % specs[k].name for k in free))
        return _checked_total(given)
    total = COUNT.check(total)
    if not free:
        if fixed != total:
            raise ScatterError("counts do not add up: the groups ask for %d samples in all but "
                               "count=%d" % (fixed, total))
        return given
    rest = total - fixed
    if rest < len(free):
        raise ScatterError("counts do not add up: count=%d leaves %d sample(s) for %d group(s) "
                           "without a count" % (total, rest, len(free)))
    shares = np.array([specs[k].share for k in free], np.float64)
    if not shares.sum() > 0:
        raise ScatterError("the shares of the groups without a count are all 0")
    counts = split_by_share(rest, shares)
    if min(counts) < 1:
        bad = free[int(np.argmin(counts))]
        raise ScatterError("group %d ('%s') is empty: its share of count=%d rounds to 0 samples"
                           % (bad, specs[bad].name, total))
    for k, c in zip(free, counts):
        given[k] = c
    return given


def footprint_area(extents, scale_min, scale_max):
    """The footprint of one instance of a group: the area of its bounding box projected on the
    plane it stands on (its local XY plane, which Align to Normal turns to the surface's
    tangent plane), dx * dy, averaged over the objects it may instance (a collection's are
    picked at random), times the mean squared scale of its instances, uniform in [scale_min,
    scale_max]: (a^2 + a b + b^2) / 3. Scale to Footprint is not counted (it averages to 1).

    Inputs: extents, a list of (dx, dy) in the instance's own units. Output: the area (0 for an
    instance flat in X or Y), in the same units squared."""
    if len(extents) == 0:
        return 0.0
    a, b = float(scale_min), float(scale_max)
    mean_box = float(np.mean([float(dx) * float(dy) for dx, dy in extents]))
    return mean_box * (a * a + a * b + b * b) / 3.0


def coverage_counts(specs, area):
    """{group index: count} of the groups given by a coverage c: the nearest integer to
    c * area / footprint, so their footprints cover the fraction c of the surface (the
    coverages may add up to 1 at most). Raises ScatterError."""
    covered = [k for k, s in enumerate(specs) if s.coverage is not None]
    if not covered:
        return {}
    if sum(specs[k].coverage for k in covered) > 1.0 + 1e-12:
        raise ScatterError("the coverages add up to %.4g: footprints cannot cover more than "
                           "the whole surface (1)" % sum(specs[k].coverage for k in covered))
    if area is None or not area > 0.0:
        raise ScatterError("coverage needs the surface's area")
    out = {}
    for k in covered:
        s = specs[k]
        label = "group %d ('%s')" % (k, s.name)
        _check_footprint(s, label, "a coverage")
        n = math.floor(s.coverage * area / s.footprint + 0.5)
        if n < 1:
            raise ScatterError("%s: coverage %.4g of %.4g gives no instance of footprint %.4g"
                               % (label, s.coverage, area, s.footprint))
        if n > INT32_MAX:
            raise ScatterError("%s: coverage %.4g asks for %d instances, more than %d"
                               % (label, s.coverage, n, INT32_MAX))
        out[k] = int(n)
    return out


def _check_footprint(s, label, what):
    if s.footprint is None:
        raise ScatterError("%s: %s needs an instance, whose footprint it is measured by"
                           % (label, what))
    if not (math.isfinite(s.footprint) and s.footprint > 0.0):
        raise ScatterError("%s: its instance has no footprint (its bounding box is flat in X "
                           "or Y)" % label)


def group_capacities(specs):
    """Each group's relative capacity: its footprint (in the surface's units squared) when it
    takes the capacity from it, else its capacity value. Raises ScatterError."""
    out = []
    for k, s in enumerate(specs):
        if s.capacity_from_footprint:
            _check_footprint(s, "group %d ('%s')" % (k, s.name), "a capacity from the footprint")
            out.append(float(s.footprint))
        else:
            out.append(float(s.capacity))
    return out


def _checked_total(counts):
    if sum(counts) > INT32_MAX:
        raise ScatterError("the groups ask for %d samples in all, more than %d"
                           % (sum(counts), INT32_MAX))
    return counts


def split_by_share(total, shares):
    """Largest-remainder split of ``total`` into integers proportional to ``shares`` (>= 0, not
    all 0); ties go to the earlier share."""
    shares = np.asarray(shares, np.float64)
    exact = total * shares / shares.sum()
    base = np.floor(exact).astype(np.int64)
    left = int(total - base.sum())
    order = np.argsort(-(exact - base), kind="stable")
    base[order[:left]] += 1
    return [int(c) for c in base]


CHANNELS = ("VALUE", "R", "G", "B", "A")


DENSITY_KINDS = ("VERTEX_GROUP", "COLOR", "ATTRIBUTE", "IMAGE")


class DensitySpec:
    """Where the density comes from: source 'NONE', 'VERTEX_GROUP', 'COLOR', 'ATTRIBUTE' (any
    float or color attribute on points, corners or faces) or 'IMAGE' (an image through the UV
    map ``uv_map``, '' = the active one), the vertex group, attribute or image ``name``, the
    color ``channel`` ('VALUE' = max(R, G, B)), ``exponent`` (density = value ^ exponent) and
    ``invert`` (value -> 1 - value first); ``feature_size`` (parameters.DENSITY_FEATURE_SIZE,
    0 = off) multiplies it by the adaptive density, ``masks`` (masks.MaskSpec) multiply it,
    ``exclusion`` (masks.ExclusionSpec or None) zeroes it near objects."""

    __slots__ = ("source", "name", "channel", "exponent", "invert", "feature_size", "uv_map",
                 "masks", "exclusion")

    def __init__(self, source="NONE", name="", channel="VALUE", exponent=1.0, invert=False,
                 feature_size=0.0, uv_map="", masks=(), exclusion=None):
        self.source = source
        self.name = name
        self.channel = channel
        self.exponent = exponent
        self.invert = invert
        self.feature_size = feature_size
        self.uv_map = uv_map
        self.masks = tuple(masks)
        self.exclusion = exclusion


def density_spec(density, channel="VALUE", exponent=1.0, invert=False, feature_size=0.0,
                 masks=(), exclusion=None):
    """The API's density arguments as a DensitySpec; ``density`` is None, ('VERTEX_GROUP',
    name), ('COLOR', name), ('ATTRIBUTE', name), ('IMAGE', image) or ('IMAGE', image, uv_map);
    ``masks`` and ``exclusion`` are checked specs (masks.py). Raises ScatterError."""
    uv_map = ""
    if density is None:
        kind, name = "NONE", ""
    elif isinstance(density, (tuple, list)) and len(density) in (2, 3):
        kind = str(density[0]).upper()
        if kind in {"COLOR_ATTRIBUTE", "VERTEX_COLOR", "COLOR"}:
            kind = "COLOR"
        if kind not in DENSITY_KINDS:
            raise ScatterError("density kind must be one of %s, not %r"
                               % (", ".join("'%s'" % k for k in DENSITY_KINDS), density[0]))
        if len(density) == 3 and kind != "IMAGE":
            raise ScatterError("only an ('IMAGE', image, uv_map) density takes a third item")
        name = density[1] if kind == "IMAGE" and not isinstance(density[1], str) else \
            str(density[1])
        if len(density) == 3:
            uv_map = str(density[2])
    else:
        raise ScatterError("density must be None, ('VERTEX_GROUP', name), ('COLOR', name), "
                           "('ATTRIBUTE', name) or ('IMAGE', image[, uv_map])")
    if channel not in CHANNELS:
        raise ScatterError("density_channel must be one of %s, not %r"
                           % (", ".join(CHANNELS), channel))
    return DensitySpec(kind, name, channel, DENSITY_EXPONENT.check(exponent),
                       _as_bool(invert, "density_invert"), DENSITY_FEATURE_SIZE.check(feature_size),
                       uv_map, masks, exclusion)


# ------------------------------------------------------------------------------------------
# Warm start and result arrays
# ------------------------------------------------------------------------------------------

def _random_surface_points(rng, vertices, triangles, masses, count):
    """``count`` points drawn with probability proportional to the triangles' masses."""
    cdf = np.cumsum(masses)
    tri = np.minimum(np.searchsorted(cdf, rng.random(count) * cdf[-1]), len(masses) - 1)
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = triangles[tri]
    return ((1 - u - v)[:, None] * vertices[t[:, 0]] + u[:, None] * vertices[t[:, 1]]
            + v[:, None] * vertices[t[:, 2]])


def adapt_warm_start(old, counts, vertices, triangles, masses, seed):
    """Initial samples for Re-scatter from the previous result, for new group counts.

    Inputs: old = dict(positions [n,3], group [n] or absent, weight [n] or absent, id [n] or
    absent) of the previous result; counts (new per-group counts); the surface (vertices,
    triangles) and each triangle's mass; seed.
    Output: dict(positions, groups, weights, ids), ordered by group. With unchanged counts the
    previous samples, weights and ids are kept as they are; otherwise each group keeps its first
    ``count`` samples and ids (weights are dropped) and the missing ones are drawn at random by
    mass, with new ids."""
    pos = np.asarray(old["positions"], np.float64)
    old_groups = np.asarray(old.get("group", np.zeros(len(pos), np.int32)), np.int32)
    weights, ids = old.get("weight"), old.get("id")
    old_counts = [int(np.sum(old_groups == k)) for k in range(len(counts))]
    if old_counts == list(counts) and len(old_groups) == sum(counts):
        order = np.argsort(old_groups, kind="stable")
        return {"positions": pos[order], "groups": old_groups[order],
                "weights": None if weights is None else np.asarray(weights, np.float64)[order],
                "ids": None if ids is None else np.asarray(ids, np.int64)[order]}
    rng = np.random.default_rng(seed)
    next_id = int(np.max(ids)) + 1 if ids is not None and len(ids) else 0
    out_pos, out_groups, out_ids = [], [], []
    for k, c in enumerate(counts):
        sel = np.nonzero(old_groups == k)[0][:c]
        missing = c - len(sel)
        if ids is not None:
            kept_ids = np.asarray(ids, np.int64)[sel]
        else:
            kept_ids = np.arange(len(sel), dtype=np.int64) + next_id
            next_id += len(sel)
        out_pos.append(pos[sel])
        out_ids.append(kept_ids)
        if missing > 0:
            out_pos.append(_random_surface_points(rng, vertices, triangles, masses, missing))
            out_ids.append(np.arange(missing, dtype=np.int64) + next_id)
            next_id += missing
        out_groups.append(np.full(c, k, np.int32))
    return {"positions": np.concatenate(out_pos), "groups": np.concatenate(out_groups),
            "weights": None, "ids": np.concatenate(out_ids)}


def sample_ids(warm, groups):
    """Stable ids of a result's samples: the warm start's, when it had exactly these samples'
    groups in this order; 0..n-1 otherwise."""
    n = len(groups)
    if warm is not None and warm.get("ids") is not None and len(warm["ids"]) == n and \
            np.array_equal(np.asarray(warm["groups"]), groups):
        return np.asarray(warm["ids"], np.int64)
    return np.arange(n, dtype=np.int64)


def footprints(capacities, density, groups, n_groups, density_max):
    """sqrt(cell area / the group's mean cell area) per sample, with cell area = capacity /
    density at the sample; the density is floored at 1e-3 of the surface's maximum
    ``density_max``, so a sample on a nearly unpainted spot gets a bounded footprint."""
    area = (np.asarray(capacities, np.float64)
            / np.maximum(np.asarray(density, np.float64), 1e-3 * density_max))
    foot = np.ones(len(area))
    for k in range(n_groups):
        sel = groups == k
        if np.any(sel):
            foot[sel] = np.sqrt(area[sel] / area[sel].mean())
    return foot
