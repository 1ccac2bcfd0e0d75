# SPDX-License-Identifier: GPL-2.0-or-later
"""Density > Masks (slope, altitude, proximity) and Density > Exclusion sub-panels, and the
Show Density toggle."""

import bpy

from . import density_preview
from .ownership import surface_object
from .panels import _ScatterPanel as ScatterPanel, _wrap as wrap


def _masks(context):
    return surface_object(context).capacity_scatter.masks


def draw_source(col, obj, st):
    """The Density panel's rows for the Attribute and Image sources."""
    if st.density_source == "ATTRIBUTE":
        col.prop_search(st, "density_attribute", obj.data, "attributes", text="Attribute")
    else:
        col.template_ID(st, "density_image", open="image.open")
        col.prop_search(st, "density_uv_map", obj.data, "uv_layers", text="UV Map")
    col.prop(st, "density_channel")


def draw_preview(col, obj, st):
    """The Show Density toggle, with the reason when the preview failed."""
    col.prop(st.masks, "show_density")
    message = density_preview.error(obj)
    if st.masks.show_density and message:
        box = col.box()
        box.alert = True
        for line in wrap(message, 30):
            box.label(text=line)


class CAPSCATTER_PT_masks(ScatterPanel, bpy.types.Panel):
    bl_label = "Masks"
    bl_parent_id = "CAPSCATTER_PT_density"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        self.layout.label(text="Masks multiply the density")


class _MaskPanel(ScatterPanel):
    bl_parent_id = "CAPSCATTER_PT_masks"
    toggle = ""
    fields = ()

    def draw_header(self, context):
        self.layout.prop(_masks(context), self.toggle, text="")

    def draw(self, context):
        layout = self.split_layout()
        mk = _masks(context)
        col = layout.column()
        col.active = getattr(mk, self.toggle)
        for name in self.fields:
            col.prop(mk, name)


class CAPSCATTER_PT_mask_slope(_MaskPanel, bpy.types.Panel):
    bl_label = "Slope"
    toggle = "use_slope"
    fields = ("slope_min", "slope_max", "slope_falloff")


class CAPSCATTER_PT_mask_altitude(_MaskPanel, bpy.types.Panel):
    bl_label = "Altitude"
    toggle = "use_altitude"
    fields = ("altitude_min", "altitude_max", "altitude_falloff")


class CAPSCATTER_PT_mask_proximity(_MaskPanel, bpy.types.Panel):
    bl_label = "Proximity"
    toggle = "use_proximity"
    fields = ("proximity_collection", "proximity_mode", "proximity_distance",
              "proximity_falloff")


class CAPSCATTER_PT_exclusion(_MaskPanel, bpy.types.Panel):
    bl_label = "Exclusion"
    bl_parent_id = "CAPSCATTER_PT_density"
    bl_options = {"DEFAULT_CLOSED"}
    toggle = "use_exclusion"

    def draw(self, context):
        layout = self.split_layout()
        mk = _masks(context)
        col = layout.column()
        col.active = mk.use_exclusion
        col.prop(mk, "exclusion_collection")
        col.prop(mk, "exclusion_distance")
        col.prop(mk, "exclusion_tolerance_auto", text="Automatic")
        sub = col.column()
        sub.active = not mk.exclusion_tolerance_auto
        sub.prop(mk, "exclusion_tolerance")


classes = (CAPSCATTER_PT_masks, CAPSCATTER_PT_mask_slope,
           CAPSCATTER_PT_mask_altitude, CAPSCATTER_PT_mask_proximity, CAPSCATTER_PT_exclusion)

_register, _unregister = bpy.utils.register_classes_factory(classes)


def register():
    _register()
    density_preview.register()


def unregister():
    density_preview.unregister()
    _unregister()
