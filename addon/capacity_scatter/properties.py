# SPDX-License-Identifier: GPL-2.0-or-later
"""Settings stored on the object (Object.capacity_scatter), so a saved .blend stays editable."""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       IntProperty, PointerProperty, StringProperty)
from bpy.types import PropertyGroup

from .parameters import DENSITY_FEATURE_SIZE
from .scatter_spec import GroupSpec


def _settings_owner(self):
    """The object whose settings ``self`` (a settings or group struct) belongs to."""
    return self.id_data if isinstance(self.id_data, bpy.types.Object) else None


_suspended = [0]


class suspend_refresh:
    """Context manager: no node-tree rebuilds while many settings are written at once."""

    def __enter__(self):
        _suspended[0] += 1

    def __exit__(self, *exc):
        _suspended[0] -= 1
        return False


def _refresh_instancing(self, context):
    """Rebuild the result's node tree after an instancing setting changed (no re-sampling)."""
    if _suspended[0]:
        return
    obj = _settings_owner(self)
    if obj is None:
        return
    from . import instancing
    settings = obj.capacity_scatter
    result = settings.result
    if result is None:
        return
    ng = instancing.modifier_tree(result)
    if ng is None:
        return
    groups = [group_spec(g) for g in settings.groups]
    try:
        instancing.build_node_tree(ng, groups, settings.display, settings.seed,
                                   instancing.world_matrix(result))
    except (KeyError, ValueError, RuntimeError) as ex:
        print("Capacity Scatter: could not rebuild the node tree:", ex)


def group_spec(g):
    """The GroupSpec of a panel group (its count, whatever the count mode)."""
    inst = g.instance_collection if g.instance_type == "COLLECTION" else g.instance_object
    return GroupSpec(
        name=g.name, instance=inst, count=g.count, share=g.share, capacity=g.capacity,
        align_to_normal=g.align_to_normal, random_spin=g.random_spin, scale_min=g.scale_min,
        scale_max=g.scale_max, scale_to_footprint=g.scale_to_footprint)


def _poll_instance_object(self, obj):
    owner = _settings_owner(self)
    return obj != owner and obj.type not in {"CAMERA", "LIGHT", "SPEAKER", "LIGHT_PROBE"}


class CAPSCATTER_PG_group(PropertyGroup):
    name: StringProperty(name="Name", default="Group")
    instance_type: EnumProperty(
        name="Instance", items=[("OBJECT", "Object", "Instance one object"),
                                ("COLLECTION", "Collection",
                                 "Instance the objects of a collection, picked at random")],
        default="OBJECT", update=_refresh_instancing)
    instance_object: PointerProperty(name="Object", type=bpy.types.Object,
                                     poll=_poll_instance_object, update=_refresh_instancing)
    instance_collection: PointerProperty(name="Collection", type=bpy.types.Collection,
                                         update=_refresh_instancing)
    count: IntProperty(name="Count", description="Number of samples of this group",
                       default=100, min=0, soft_max=1000000)
    share: FloatProperty(name="Share", description="Share of the total count (relative)",
                         default=1.0, min=0.0, soft_max=100.0)
    capacity: FloatProperty(name="Capacity",
                            description="Relative capacity: the footprint of each sample, as a "
                                        "multiple of the other groups' (density-weighted area)",
                            default=1.0, min=1e-6, soft_max=100.0)
    align_to_normal: BoolProperty(name="Align to Normal", default=True,
                                  update=_refresh_instancing)
    random_spin: FloatProperty(name="Random Spin", description="Random rotation about the "
                               "normal, as a fraction of a full turn", default=1.0, min=0.0,
                               max=1.0, subtype="FACTOR", update=_refresh_instancing)
    scale_min: FloatProperty(name="Scale Min", default=1.0, min=0.0, soft_max=10.0,
                             update=_refresh_instancing)
    scale_max: FloatProperty(name="Scale Max", default=1.0, min=0.0, soft_max=10.0,
                             update=_refresh_instancing)
    scale_to_footprint: BoolProperty(
        name="Scale to Footprint", description="Scale each instance by the square root of its "
        "cell's area relative to the group mean", default=False, update=_refresh_instancing)


class CAPSCATTER_PG_settings(PropertyGroup):
    count_mode: EnumProperty(
        name="Counts", items=[("TOTAL", "Total", "A total count split by the groups' shares"),
                              ("PER_GROUP", "Per Group", "Each group gives its own count")],
        default="TOTAL")
    count: IntProperty(name="Count", description="Total number of samples", default=1000,
                       min=1, soft_max=200000)
    density_source: EnumProperty(
        name="Density", items=[("NONE", "Uniform", "Uniform density"),
                               ("VERTEX_GROUP", "Vertex Group", "Weight-painted vertex group"),
                               ("COLOR", "Color Attribute", "Vertex-painted color attribute")],
        default="NONE")
    density_vertex_group: StringProperty(name="Vertex Group")
    density_color: StringProperty(name="Color Attribute")
    density_channel: EnumProperty(
        name="Channel", items=[("VALUE", "Value", "max(R, G, B)"), ("R", "Red", ""),
                               ("G", "Green", ""), ("B", "Blue", ""), ("A", "Alpha", "")],
        default="VALUE")
    density_exponent: FloatProperty(name="Contrast", description="Density = value ^ contrast",
                                    default=1.0, min=0.01, soft_max=8.0)
    density_invert: BoolProperty(name="Invert", description="Use 1 - value", default=False)
    density_feature_size: FloatProperty(
        name="Adaptive", description=DENSITY_FEATURE_SIZE.description,
        default=DENSITY_FEATURE_SIZE.default, min=DENSITY_FEATURE_SIZE.lo,
        max=DENSITY_FEATURE_SIZE.hi)
    groups: CollectionProperty(type=CAPSCATTER_PG_group)
    active_group_index: IntProperty(default=0)
    seed: IntProperty(name="Seed", default=0, min=0, update=_refresh_instancing)
    tolerance: FloatProperty(name="Tolerance", description="Maximum relative capacity error",
                             default=1e-4, min=1e-7, max=0.5, precision=6)
    max_rounds: IntProperty(name="Max Rounds",
                            description="Cap on the outer rounds of the optimization; 0 = automatic "
                                        "(12, or 60 without the randomness improvement, which then "
                                        "relaxes to the regular CCVT)",
                            default=0, min=0, soft_max=200)
    randomness: BoolProperty(name="Randomness Improvement", default=True)
    display: EnumProperty(
        name="Viewport Display",
        items=[("FULL", "Full", "Show the instances"),
               ("BOUNDS", "Bounds", "Show bounding boxes in the viewport (render is full)"),
               ("POINTS", "Points", "Show only the points in the viewport (render is full)")],
        default="FULL", update=_refresh_instancing)
    result: PointerProperty(name="Result", type=bpy.types.Object,
                            description="The point object of the last scatter")
    source: PointerProperty(name="Source", type=bpy.types.Object,
                            description="On a result object: the surface it was scattered on")


classes = (CAPSCATTER_PG_group, CAPSCATTER_PG_settings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Object.capacity_scatter = PointerProperty(type=CAPSCATTER_PG_settings)


def unregister():
    del bpy.types.Object.capacity_scatter
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
