# SPDX-License-Identifier: GPL-2.0-or-later
"""What the panel says about a surface's result: whether it still matches the settings, and
the area and spacing the settings give each instance.

A scatter records the sampling inputs it used on its result object (an ID property, so it is
saved with the file), with the scale of the surface's transform. The instancing settings are
not part of it: changing them rebuilds the node tree at once and never makes the result
stale."""

import math

import bpy
import numpy as np

from . import features, footprint, mask_settings
from .ownership import owned_result, settings_surfaces
from .parameters import ScatterError
from .properties import group_specs
from .scatter_spec import group_capacities, resolve_counts, split_by_share

RECORD_KEY = "capacity_scatter_inputs"


def inputs_signature(st):
    """The settings that decide where the samples go, as one string (counts as resolved, so
    a total split by shares and the same counts per group are the same input)."""
    counts = group_counts(st)
    groups = tuple(zip(counts or (), capacities(st) or ()))
    density = st.density_source
    if density == "VERTEX_GROUP":
        density = (density, st.density_vertex_group)
    elif density == "COLOR":
        density = (density, st.density_color, st.density_channel)
    elif density == "ATTRIBUTE":
        density = (density, st.density_attribute, st.density_channel)
    elif density == "IMAGE":
        density = (density, st.density_image.name if st.density_image else None,
                   st.density_uv_map, st.density_channel)
    if st.density_source != "NONE":
        density = (density, st.density_exponent, st.density_invert)
    density = (density, st.density_feature_size)
    masks = mask_settings.signature(st)
    if masks:
        density = (density, masks)
    curves = features.settings_signature(st)
    if curves is not None:
        density = (density, curves)
    rounds = None if st.max_rounds_auto else st.max_rounds
    surfaces = tuple((s.object.name, _stretch(s.object)) for s in st.surfaces
                     if s.object is not None)
    collection = st.surface_collection.name if st.surface_collection is not None else None
    inputs = (groups, density, st.seed, st.tolerance, rounds, st.randomness,
              _stretch(st.id_data))
    if surfaces or collection is not None:
        inputs += (surfaces, collection)
    return repr(inputs)


def _stretch(obj):
    """How the object's transform stretches its surface (the singular values of its linear
    part, to 6 digits): capacities are world areas, so scaling the surface makes a result
    stale, while moving or turning it does not (the result follows)."""
    if obj is None or not hasattr(obj, "matrix_world"):
        return None
    m = np.array(obj.matrix_world, dtype=np.float64)[:3, :3]
    return tuple(float("%.6g" % x) for x in np.linalg.svd(m, compute_uv=False))


def mark_current(source):
    """Record on the source's result that it was made from the current settings."""
    result = owned_result(source)
    if result is not None:
        result[RECORD_KEY] = inputs_signature(source.capacity_scatter)


def is_out_of_date(source):
    """True when a sampling setting changed since the result was made (False when the result
    carries no record, as results made before the record existed)."""
    result = owned_result(source)
    if result is None:
        return False
    recorded = result.get(RECORD_KEY)
    return recorded is not None and recorded != inputs_signature(source.capacity_scatter)


def group_counts(st):
    """Samples per group the settings ask for (shares split the total, coverages give counts
    on the surfaces' area, as a scatter would), or None when they do not resolve (no groups,
    shares all 0, a coverage without a footprint...)."""
    if len(st.groups) == 0:
        return None
    if st.count_mode == "PER_GROUP":
        return [g.count for g in st.groups]
    if st.count_mode == "COVERAGE":
        specs = measured_specs(st)
        try:
            area = footprint.surfaces_area(settings_surfaces(st.id_data),
                                           bpy.context.evaluated_depsgraph_get())
            return resolve_counts(None, specs, area) if specs else None
        except ScatterError:
            return None
    shares = [g.share for g in st.groups]
    if not sum(shares) > 0.0:
        return None
    return split_by_share(st.count, shares)


def measured_specs(st):
    """The settings' GroupSpecs with their instances' footprints, or None."""
    specs = group_specs(st)
    try:
        footprint.fill_footprints(specs, bpy.context.evaluated_depsgraph_get())
    except footprint.FootprintError:
        return None
    return specs


def capacities(st):
    """Each group's relative capacity (its footprint when it takes it from there), or None
    when a footprint is missing."""
    if not any(g.capacity_from_footprint for g in st.groups):
        return [g.capacity for g in st.groups]
    specs = measured_specs(st)
    try:
        return group_capacities(specs) if specs else None
    except ScatterError:
        return None


def total_mass(results):
    """The density-weighted world area the samples of a scatter's results share (the sum of
    their target capacities), or None."""
    total = 0.0
    for result in results:
        attr = result.data.attributes.get("capacity")
        if attr is None or attr.domain != "POINT":
            return None
        buf = np.empty(len(attr.data), np.float32)
        attr.data.foreach_get("value", buf)
        total += float(buf.astype(np.float64).sum())
    return total if total > 0.0 else None


def per_instance(st, mass, k):
    """(area, spacing) of one instance of group k for the current counts and capacities, on a
    surface of density-weighted area ``mass``: area = mass * c_k / sum_j n_j c_j, and spacing
    the distance between neighbours of a hexagonal packing of cells of that area,
    sqrt(2 area / sqrt 3). Where the density is below 1 cells grow by 1 / density. None when
    the counts do not resolve."""
    counts, caps = group_counts(st), capacities(st)
    if counts is None or caps is None or mass is None:
        return None
    weight = sum(n * c for n, c in zip(counts, caps))
    if not weight > 0.0:
        return None
    area = mass * caps[k] / weight
    return area, math.sqrt(2.0 * area / math.sqrt(3.0))
