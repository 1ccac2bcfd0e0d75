# SPDX-License-Identifier: GPL-2.0-or-later
"""The masks' and the exclusion's settings on the object (Object.capacity_scatter.masks); their
domains and meanings come from masks.py. Slopes are stored as angles (radians, shown in the
scene's angle unit); masks.py works in degrees."""

import math

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, PointerProperty
from bpy.types import PropertyGroup

from . import masks as M


def _angle(param, name, default):
    lim = {k: math.radians(v) for k, v in param.blender_limits().items()}
    return FloatProperty(name=name, description=param.description, subtype="ANGLE",
                         default=math.radians(default), update=_refresh_preview, **lim)


def _length(param, name, default=None):
    return FloatProperty(name=name, description=param.description, subtype="DISTANCE",
                         default=param.default if default is None else default,
                         update=_refresh_preview, **param.blender_limits())


def _refresh_preview(self, context):
    from . import density_preview
    density_preview.refresh(self.id_data, context)


def _toggle_preview(self, context):
    from . import density_preview
    density_preview.toggle(self.id_data, context)


class CAPSCATTER_PG_masks(PropertyGroup):
    use_slope: BoolProperty(name="Slope", description="Multiply the density by a slope mask",
                            default=False, update=_refresh_preview)
    slope_min: _angle(M.SLOPE_MIN, "Min", M.SLOPE_MIN.default)
    slope_max: _angle(M.SLOPE_MAX, "Max", M.SLOPE_MAX.default)
    slope_falloff: _angle(M.SLOPE_FALLOFF, "Falloff", M.SLOPE_FALLOFF.default)
    use_altitude: BoolProperty(name="Altitude", description="Multiply the density by an "
                               "altitude (world Z) mask", default=False, update=_refresh_preview)
    altitude_min: _length(M.ALTITUDE_MIN, "Min")
    altitude_max: _length(M.ALTITUDE_MAX, "Max")
    altitude_falloff: _length(M.ALTITUDE_FALLOFF, "Falloff")
    use_proximity: BoolProperty(name="Proximity", description="Multiply the density by the "
                                "distance to the objects of a collection", default=False,
                                update=_refresh_preview)
    proximity_collection: PointerProperty(name="Objects", type=bpy.types.Collection,
                                          description="Meshes and curves to measure the "
                                                      "distance to", update=_refresh_preview)
    proximity_mode: EnumProperty(
        name="Mode", items=[("AVOID", "Avoid", "Fewer samples near the objects"),
                            ("ATTRACT", "Attract", "Samples only near the objects")],
        default="AVOID", update=_refresh_preview)
    proximity_distance: _length(M.PROXIMITY_DISTANCE, "Distance")
    proximity_falloff: _length(M.PROXIMITY_FALLOFF, "Falloff")
    use_exclusion: BoolProperty(name="Exclusion", description="No sample within a distance of "
                                "the objects of a collection (exact)", default=False,
                                update=_refresh_preview)
    exclusion_collection: PointerProperty(name="Objects", type=bpy.types.Collection,
                                          description="Meshes to keep samples away from",
                                          update=_refresh_preview)
    exclusion_distance: _length(M.EXCLUSION_DISTANCE, "Distance")
    exclusion_tolerance_auto: BoolProperty(name="Automatic Tolerance",
                                           description="Tolerance: " + M.EXCLUSION_TOLERANCE.automatic,
                                           default=True, update=_refresh_preview)
    exclusion_tolerance: _length(M.EXCLUSION_TOLERANCE, "Tolerance", default=0.05)
    show_density: BoolProperty(
        name="Show Density", description="Preview the final density (masks and exclusion "
        "included) on a temporary copy of the surface; removed when off and before saving",
        default=False, update=_toggle_preview)


classes = (CAPSCATTER_PG_masks,)
