# SPDX-License-Identifier: GPL-2.0-or-later
"""View3D > Sidebar > Scatter."""

import bpy

from . import native
from .operators import surface_object


class CAPSCATTER_PT_scatter(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Scatter"
    bl_label = "Capacity Scatter"

    @classmethod
    def poll(cls, context):
        return surface_object(context) is not None

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        err = native.load_error()
        if err:
            box = layout.box()
            box.alert = True
            box.label(text="Native library unavailable", icon="ERROR")
            col = box.column(align=True)
            for line in _wrap(err, 48):
                col.label(text=line)
        obj = surface_object(context)
        st = obj.capacity_scatter
        if context.object is not obj:
            layout.label(text="Result of %s" % obj.name, icon="INFO")

        col = layout.column()
        col.prop(st, "count_mode")
        sub = col.row()
        sub.active = st.count_mode == "TOTAL"
        sub.prop(st, "count")

        col = layout.column()
        col.prop(st, "density_source")
        if st.density_source == "VERTEX_GROUP":
            col.prop_search(st, "density_vertex_group", obj, "vertex_groups", text="Group")
        elif st.density_source == "COLOR":
            attrs = getattr(obj.data, "color_attributes", None)
            if attrs is not None:
                col.prop_search(st, "density_color", obj.data, "color_attributes", text="Color")
            else:
                col.prop(st, "density_color")
            col.prop(st, "density_channel")
        if st.density_source != "NONE":
            col.prop(st, "density_exponent")
            col.prop(st, "density_invert")
        col.prop(st, "seed")


class CAPSCATTER_PT_groups(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Scatter"
    bl_label = "Capacity Groups"
    bl_parent_id = "CAPSCATTER_PT_scatter"

    def draw(self, context):
        layout = self.layout
        obj = surface_object(context)
        st = obj.capacity_scatter
        row = layout.row()
        row.template_list("CAPSCATTER_UL_groups", "", st, "groups", st, "active_group_index",
                          rows=3)
        col = row.column(align=True)
        col.operator("capacity_scatter.group_add", icon="ADD", text="")
        col.operator("capacity_scatter.group_remove", icon="REMOVE", text="")
        col.separator()
        col.operator("capacity_scatter.group_move", icon="TRIA_UP", text="").direction = "UP"
        col.operator("capacity_scatter.group_move", icon="TRIA_DOWN", text="").direction = "DOWN"
        if 0 <= st.active_group_index < len(st.groups):
            g = st.groups[st.active_group_index]
            layout.use_property_split = True
            layout.use_property_decorate = False
            col = layout.column()
            col.prop(g, "instance_type")
            if g.instance_type == "COLLECTION":
                col.prop(g, "instance_collection")
            else:
                col.prop(g, "instance_object")
            if st.count_mode == "PER_GROUP":
                col.prop(g, "count")
            else:
                col.prop(g, "share")
            col.prop(g, "capacity")
            col.prop(g, "align_to_normal")
            col.prop(g, "random_spin")
            sub = col.column(align=True)
            sub.prop(g, "scale_min", text="Scale Min")
            sub.prop(g, "scale_max", text="Max")
            col.prop(g, "scale_to_footprint")


class CAPSCATTER_PT_quality(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Scatter"
    bl_label = "Quality"
    bl_parent_id = "CAPSCATTER_PT_scatter"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        st = surface_object(context).capacity_scatter
        col = layout.column()
        col.prop(st, "tolerance")
        col.prop(st, "max_rounds")
        col.prop(st, "randomness")


class CAPSCATTER_PT_run(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Scatter"
    bl_label = "Run"
    bl_parent_id = "CAPSCATTER_PT_scatter"
    bl_options = {"HIDE_HEADER"}

    def draw(self, context):
        layout = self.layout
        obj = surface_object(context)
        st = obj.capacity_scatter
        col = layout.column(align=True)
        col.enabled = not native.load_error()
        row = col.row(align=True)
        row.scale_y = 1.4
        row.operator("capacity_scatter.scatter", text="Scatter", icon="PARTICLES").warm = False
        sub = row.row(align=True)
        sub.enabled = st.result is not None
        sub.operator("capacity_scatter.scatter", text="Re-scatter", icon="FILE_REFRESH").warm = True
        row = col.row(align=True)
        row.operator("capacity_scatter.clear", icon="TRASH")
        row.operator("capacity_scatter.make_real", icon="OUTLINER_OB_GROUP_INSTANCE")
        if st.result is not None:
            layout.prop(st, "display", expand=True)
            layout.label(text="%s: %d samples" % (st.result.name, len(st.result.data.vertices)),
                         icon="POINTCLOUD_DATA")


def _wrap(text, width):
    words, lines, line = text.split(), [], ""
    for w in words:
        if line and len(line) + 1 + len(w) > width:
            lines.append(line)
            line = w
        else:
            line = (line + " " + w).strip()
    if line:
        lines.append(line)
    return lines


classes = (CAPSCATTER_PT_scatter, CAPSCATTER_PT_groups, CAPSCATTER_PT_quality, CAPSCATTER_PT_run)

register, unregister = bpy.utils.register_classes_factory(classes)
