# SPDX-License-Identifier: GPL-2.0-or-later
"""The panel's density, mask and exclusion settings as the specs the scatter reads (the same
checks as the Python API's arguments)."""

import math

from . import masks
from .scatter_spec import density_spec


def _collection_objects(coll, label):
    if coll is None:
        raise masks.ScatterError("%s: choose a collection of objects" % label)
    return list(coll.all_objects)


def _resolve(value, label):
    return value   # already objects


def mask_specs(mk):
    """The enabled masks of a CAPSCATTER_PG_masks, in a fixed order (slope, altitude,
    proximity). Raises ScatterError."""
    out = []
    if mk.use_slope:
        out.append(masks.mask_spec_from_dict(dict(
            kind="SLOPE", min=math.degrees(mk.slope_min), max=math.degrees(mk.slope_max),
            falloff=math.degrees(mk.slope_falloff)), _resolve))
    if mk.use_altitude:
        out.append(masks.mask_spec_from_dict(dict(
            kind="ALTITUDE", min=mk.altitude_min, max=mk.altitude_max,
            falloff=mk.altitude_falloff), _resolve))
    if mk.use_proximity:
        out.append(masks.mask_spec_from_dict(dict(
            kind="PROXIMITY", objects=_collection_objects(mk.proximity_collection,
                                                          "proximity mask"),
            mode=mk.proximity_mode, distance=mk.proximity_distance,
            falloff=mk.proximity_falloff), _resolve))
    return out


def exclusion(mk):
    if not mk.use_exclusion:
        return None
    return masks.exclusion_spec(_collection_objects(mk.exclusion_collection, "exclusion"),
                                mk.exclusion_distance,
                                None if mk.exclusion_tolerance_auto else mk.exclusion_tolerance,
                                _resolve)


def density_from_settings(st):
    """A DensitySpec of Object.capacity_scatter (raises ScatterError)."""
    src = st.density_source
    density = None
    if src == "VERTEX_GROUP":
        density = ("VERTEX_GROUP", st.density_vertex_group)
    elif src == "COLOR":
        density = ("COLOR", st.density_color)
    elif src == "ATTRIBUTE":
        density = ("ATTRIBUTE", st.density_attribute)
    elif src == "IMAGE":
        density = ("IMAGE", st.density_image.name if st.density_image else "",
                   st.density_uv_map)
    mk = st.masks
    return density_spec(density, st.density_channel, st.density_exponent, st.density_invert,
                        st.density_feature_size, mask_specs(mk), exclusion(mk))


def signature(st):
    """The mask and exclusion settings that decide the samples, as a plain value."""
    mk = st.masks
    out = []
    if mk.use_slope:
        out.append(("slope", mk.slope_min, mk.slope_max, mk.slope_falloff))
    if mk.use_altitude:
        out.append(("altitude", mk.altitude_min, mk.altitude_max, mk.altitude_falloff))
    if mk.use_proximity:
        c = mk.proximity_collection
        out.append(("proximity", c.name if c else None, mk.proximity_mode,
                    mk.proximity_distance, mk.proximity_falloff))
    if mk.use_exclusion:
        c = mk.exclusion_collection
        out.append(("exclusion", c.name if c else None, mk.exclusion_distance,
                    None if mk.exclusion_tolerance_auto else mk.exclusion_tolerance))
    return tuple(out)
