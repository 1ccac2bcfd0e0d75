# SPDX-License-Identifier: GPL-2.0-or-later
"""Settings stored on the object (Object.capacity_scatter), so a saved .blend stays editable."""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       IntProperty, PointerProperty, StringProperty)
from bpy.types import PropertyGroup

from . import features as F
from . import parameters as P
from .mask_properties import CAPSCATTER_PG_masks, _refresh_preview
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
    if obj is not None:
        rebuild_node_tree(obj, context.scene if context is not None else bpy.context.scene)


def viewport_settings(settings):
    """The ViewportSettings of an object's settings."""
    return P.ViewportSettings(settings.display_percentage, settings.camera_culling,
                              settings.camera_margin)


def rebuild_node_tree(obj, scene, unfiltered=False):
    """Rebuild the node tree of each of obj's results from obj's settings; ``unfiltered``:
    every instance shown in full (Make Real reads them from the viewport)."""
    from . import instancing
    from .ownership import owned_results
    settings = obj.capacity_scatter
    groups = [group_spec(g) for g in settings.groups]
    display = "FULL" if unfiltered else settings.display
    view = None if unfiltered else viewport_settings(settings)
    for result in owned_results(obj):
        ng = instancing.modifier_tree(result)
        if ng is None:
            continue
        try:
            instancing.build_node_tree(ng, groups, display, settings.seed,
                                       instancing.world_matrix(result), view=view, scene=scene)
        except (KeyError, ValueError, RuntimeError, P.ScatterError) as ex:
            print("Capacity Scatter: could not rebuild the node tree:", ex)


def group_spec(g):
    """The GroupSpec of a panel group (its count, whatever the count mode)."""
    inst = g.instance_collection if g.instance_type == "COLLECTION" else g.instance_object
    return GroupSpec(
        name=g.name, instance=inst, count=g.count, share=g.share, capacity=g.capacity,
        capacity_from_footprint=g.capacity_from_footprint, align_to_normal=g.align_to_normal,
        random_spin=g.random_spin, scale_min=g.scale_min, scale_max=g.scale_max,
        scale_to_footprint=g.scale_to_footprint)


def group_specs(st):
    """The panel's groups as GroupSpecs for its count mode: a count per group (PER_GROUP), a
    coverage per group (COVERAGE), or shares of the total (TOTAL); no group: points only (as
    the API's groups=None). Instances are as stored (api.resolve_instance checks them)."""
    if len(st.groups) == 0:
        return [GroupSpec(name="points")]
    specs = []
    for g in st.groups:
        spec = group_spec(g)
        if st.count_mode != "PER_GROUP":
            spec.count = None
        if st.count_mode == "COVERAGE":
            spec.coverage = g.coverage
        specs.append(spec)
    return specs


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
    count: IntProperty(name="Count", description=P.GROUP_COUNT.description,
                       default=P.GROUP_COUNT.default, soft_max=1000000,
                       **P.GROUP_COUNT.blender_limits())
    share: FloatProperty(name="Share", description=P.SHARE.description,
                         default=P.SHARE.default, soft_max=100.0, **P.SHARE.blender_limits())
    coverage: FloatProperty(name="Coverage", description=P.COVERAGE.description,
                            default=P.COVERAGE.default, subtype="FACTOR",
                            **P.COVERAGE.blender_limits())
    capacity_from_footprint: BoolProperty(
        name="From Footprint", description="The capacity is the footprint of the instance "
        "(its bounding box's X by Y area times the mean squared scale), so bigger instances "
        "own proportionally more of the surface", default=False)
    capacity: FloatProperty(name="Capacity", description=P.CAPACITY.description,
                            default=P.CAPACITY.default, soft_min=1e-3, soft_max=100.0,
                            **P.CAPACITY.blender_limits())
    align_to_normal: BoolProperty(name="Align to Normal", default=True,
                                  update=_refresh_instancing)
    random_spin: FloatProperty(name="Random Spin", description=P.RANDOM_SPIN.description,
                               default=P.RANDOM_SPIN.default, subtype="FACTOR",
                               update=_refresh_instancing, **P.RANDOM_SPIN.blender_limits())
    scale_min: FloatProperty(name="Scale Min", description=P.SCALE.description,
                             default=P.SCALE.default, soft_max=10.0, update=_refresh_instancing,
                             **P.SCALE.blender_limits())
    scale_max: FloatProperty(name="Scale Max", description=P.SCALE.description,
                             default=P.SCALE.default, soft_max=10.0, update=_refresh_instancing,
                             **P.SCALE.blender_limits())
    scale_to_footprint: BoolProperty(
        name="Scale to Footprint", description="Scale each instance by the square root of its "
        "cell's area relative to the group mean", default=False, update=_refresh_instancing)


def _poll_surface(self, obj):
    from .ownership import is_result
    return obj.type == "MESH" and obj != _settings_owner(self) and not is_result(obj)


class CAPSCATTER_PG_surface(PropertyGroup):
    """Another surface scattered with the owner as one surface."""
    object: PointerProperty(name="Surface", type=bpy.types.Object, poll=_poll_surface)


class CAPSCATTER_PG_part(PropertyGroup):
    """The result of one of the other surfaces (see ownership.py)."""
    surface: PointerProperty(name="Surface", type=bpy.types.Object)
    result: PointerProperty(name="Result", type=bpy.types.Object)


def _live_changed(self, context):
    obj = _settings_owner(self)
    if obj is not None:
        from . import live
        live.set_live(obj, self.live)


class CAPSCATTER_PG_settings(PropertyGroup):
    count_mode: EnumProperty(
        name="Counts", items=[("TOTAL", "Total", "A total count split by the groups' shares"),
                              ("PER_GROUP", "Per Group", "Each group gives its own count"),
                              ("COVERAGE", "Coverage", "Each group gives the fraction of the "
                               "surface its instances' footprints cover")],
        default="TOTAL")
    count: IntProperty(name="Count", description=P.COUNT.description, default=P.COUNT.default,
                       soft_max=200000, **P.COUNT.blender_limits())
    density_source: EnumProperty(
        name="Density", items=[("NONE", "Uniform", "Uniform density"),
                               ("VERTEX_GROUP", "Vertex Group", "Weight-painted vertex group"),
                               ("COLOR", "Color Attribute", "Vertex-painted color attribute"),
                               ("ATTRIBUTE", "Attribute", "Any float or color attribute on "
                                "points, face corners or faces (also one Geometry Nodes "
                                "computes)"),
                               ("IMAGE", "Image", "An image texture through a UV map")],
        default="NONE", update=_refresh_preview)
    density_vertex_group: StringProperty(name="Vertex Group", update=_refresh_preview)
    density_color: StringProperty(name="Color Attribute", update=_refresh_preview)
    density_attribute: StringProperty(name="Attribute", update=_refresh_preview)
    density_image: PointerProperty(name="Image", type=bpy.types.Image, update=_refresh_preview)
    density_uv_map: StringProperty(name="UV Map", description="The UV map the image is read "
                                   "through (empty: the active one)", update=_refresh_preview)
    density_channel: EnumProperty(
        name="Channel", items=[("VALUE", "Value", "max(R, G, B)"), ("R", "Red", ""),
                               ("G", "Green", ""), ("B", "Blue", ""), ("A", "Alpha", "")],
        default="VALUE")
    density_exponent: FloatProperty(name="Contrast", description=P.DENSITY_EXPONENT.description,
                                    default=P.DENSITY_EXPONENT.default, soft_min=0.01,
                                    soft_max=8.0, **P.DENSITY_EXPONENT.blender_limits())
    density_invert: BoolProperty(name="Invert", description="Use 1 - value", default=False)
    density_feature_size: FloatProperty(
        name="Adaptive", description=P.DENSITY_FEATURE_SIZE.description,
        default=P.DENSITY_FEATURE_SIZE.default, **P.DENSITY_FEATURE_SIZE.blender_limits())
    masks: PointerProperty(type=CAPSCATTER_PG_masks)
    use_features: BoolProperty(
        name="Keep on Features", description="Keep the samples on the feature curves (sharp "
        "edges) and one sample at each of their corners", default=False)
    feature_sharp: BoolProperty(name="Marked Sharp", description="The edges marked Sharp "
                                "(Edge > Mark Sharp) are feature curves", default=True)
    feature_by_angle: BoolProperty(name="By Angle", description="The edges sharper than "
                                   "Angle are feature curves", default=False)
    feature_angle: FloatProperty(name="Angle", description=F.FEATURE_ANGLE.description,
                                 default=F.FEATURE_ANGLE.default, precision=1,
                                 **F.FEATURE_ANGLE.blender_limits())
    feature_boundary: BoolProperty(name="Boundary", description="The edges of the open "
                                   "boundary (edges of one face) are feature curves",
                                   default=False)
    surfaces: CollectionProperty(type=CAPSCATTER_PG_surface)
    active_surface_index: IntProperty(default=0)
    surface_collection: PointerProperty(
        name="Collection", type=bpy.types.Collection,
        description="Also scatter on the mesh objects of this collection, as one surface with "
                    "this object")
    parts: CollectionProperty(type=CAPSCATTER_PG_part)
    groups: CollectionProperty(type=CAPSCATTER_PG_group)
    active_group_index: IntProperty(default=0)
    seed: IntProperty(name="Seed", description=P.SEED.description, default=P.SEED.default,
                      update=_refresh_instancing, **P.SEED.blender_limits())
    tolerance: FloatProperty(name="Tolerance", description=P.TOLERANCE.description,
                             default=P.TOLERANCE.default, soft_min=1e-8, soft_max=0.5,
                             precision=6, **P.TOLERANCE.blender_limits())
    max_rounds_auto: BoolProperty(name="Automatic Rounds",
                                  description="The sampler chooses the number of rounds: "
                                              + P.MAX_ROUNDS.automatic,
                                  default=True)
    max_rounds: IntProperty(name="Max Rounds", description=P.MAX_ROUNDS.description,
                            default=12, soft_max=200, **P.MAX_ROUNDS.blender_limits())
    randomness: BoolProperty(name="Randomness Improvement", default=P.RANDOMNESS_DEFAULT)
    display: EnumProperty(
        name="Viewport Display",
        items=[("FULL", "Full", "Show the instances"),
               ("BOUNDS", "Bounds", "Show bounding boxes in the viewport (render is full)"),
               ("POINTS", "Points", "Show only the points in the viewport (render is full)")],
        default="FULL", update=_refresh_instancing)
    display_percentage: FloatProperty(
        name="Display", description=P.DISPLAY_PERCENTAGE.description,
        default=P.DISPLAY_PERCENTAGE.default, subtype="PERCENTAGE", update=_refresh_instancing,
        **P.DISPLAY_PERCENTAGE.blender_limits())
    camera_culling: EnumProperty(name="Camera Culling", items=P.CAMERA_CULLING, default="NONE",
                                 update=_refresh_instancing)
    camera_margin: FloatProperty(
        name="Margin", description=P.CAMERA_MARGIN.description, default=P.CAMERA_MARGIN.default,
        soft_max=1.0, subtype="FACTOR", update=_refresh_instancing,
        **P.CAMERA_MARGIN.blender_limits())
    live: BoolProperty(
        name="Live", description="Re-scatter in the background after each change of the "
        "density (a paint stroke, a density setting), starting from the current result so the "
        "samples away from the change stay where they are", default=False,
        update=_live_changed)
    result: PointerProperty(name="Result", type=bpy.types.Object,
                            description="The point object of the last scatter")
    source: PointerProperty(name="Source", type=bpy.types.Object,
                            description="On a result object: the surface it was scattered on")
    is_result: BoolProperty(name="Is Result", description="This object is a scatter result "
                            "(never a surface), even after its source was deleted",
                            default=False)


classes = (CAPSCATTER_PG_masks, CAPSCATTER_PG_group, CAPSCATTER_PG_surface,
           CAPSCATTER_PG_part, CAPSCATTER_PG_settings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Object.capacity_scatter = PointerProperty(type=CAPSCATTER_PG_settings)


def unregister():
    del bpy.types.Object.capacity_scatter
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
