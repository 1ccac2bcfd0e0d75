# SPDX-License-Identifier: GPL-2.0-or-later
"""The Python API's mask and exclusion arguments (objects resolved in the file) and their
storage in the panel's settings, so the panel's Scatter repeats an API call."""

import math

import bpy

from . import masks
from .parameters import ScatterError


def object_or_collection(name, what):
    """The object, else the collection, of this file named ``name`` (raises ScatterError
    "<what> '<name>' is neither ..." when there is neither)."""
    found = bpy.data.objects.get(name) or bpy.data.collections.get(name)
    if found is None:
        raise ScatterError("%s '%s' is neither an object nor a collection in this file"
                           % (what, name))
    return found


def resolve_objects(value, label):
    """Objects from an object, a collection, a name, or a list of those (raises ScatterError
    for a name not in the file or anything else)."""
    items = value if isinstance(value, (list, tuple)) else [value]
    out = []
    for v in items:
        if isinstance(v, str):
            v = object_or_collection(v, label + ":")
        if isinstance(v, bpy.types.Collection):
            out.extend(v.all_objects)
        elif isinstance(v, bpy.types.Object):
            out.append(v)
        else:
            raise ScatterError("%s: expected objects or a collection, not %s"
                               % (label, type(v).__name__))
    return out


def _collection_of(value):
    return value if isinstance(value, bpy.types.Collection) else None


def specs_from_arguments(mask_dicts, exclude, exclude_distance, exclude_tolerance):
    """(list of masks.MaskSpec, masks.ExclusionSpec or None) of scatter()'s arguments."""
    if mask_dicts is None:
        mask_dicts = []
    if not isinstance(mask_dicts, (list, tuple)):
        raise ScatterError("masks must be a list of dicts")
    specs = []
    for d in mask_dicts:
        spec = masks.mask_spec_from_dict(d, resolve_objects)
        if spec.kind == "PROXIMITY":
            spec.collection = _collection_of(d.get("objects"))
        specs.append(spec)
    if exclude is None:
        if exclude_distance is not None or exclude_tolerance is not None:
            raise ScatterError("exclude_distance and exclude_tolerance need exclude=objects")
        return specs, None
    exclusion = masks.exclusion_spec(
        exclude, masks.EXCLUSION_DISTANCE.default if exclude_distance is None
        else exclude_distance, exclude_tolerance, resolve_objects)
    exclusion.collection = _collection_of(exclude)
    return specs, exclusion


def store_masks(mk, mask_specs, exclusion):
    """Write the specs into a CAPSCATTER_PG_masks (objects given as a list rather than a
    collection cannot be stored: that mask is left off, and the panel shows the result as out
    of date)."""
    mk.use_slope = mk.use_altitude = mk.use_proximity = mk.use_exclusion = False
    for m in mask_specs:
        if m.kind == "SLOPE":
            mk.use_slope = True
            mk.slope_min, mk.slope_max = math.radians(m.lo), math.radians(m.hi)
            mk.slope_falloff = math.radians(m.falloff)
        elif m.kind == "ALTITUDE":
            mk.use_altitude = True
            mk.altitude_min, mk.altitude_max, mk.altitude_falloff = m.lo, m.hi, m.falloff
        elif m.collection is not None:
            mk.use_proximity = True
            mk.proximity_collection = m.collection
            mk.proximity_mode = m.mode
            mk.proximity_distance, mk.proximity_falloff = m.distance, m.falloff
    if exclusion is not None and exclusion.collection is not None:
        mk.use_exclusion = True
        mk.exclusion_collection = exclusion.collection
        mk.exclusion_distance = exclusion.distance
        mk.exclusion_tolerance_auto = exclusion.tolerance is None
        if exclusion.tolerance is not None:
            mk.exclusion_tolerance = exclusion.tolerance
