# SPDX-License-Identifier: GPL-2.0-or-later
"""View3D > Sidebar > Scatter: the surface's settings, its capacity groups, quality, and the
result. Laid out as Blender's own panels (property split, short labels, sub-panels) so that
nothing is cut at the default sidebar width."""

import bpy

from . import live, native, result_info
from .ownership import owned_result, owned_results, surface_object


class _ScatterPanel:
    """What every panel of the tab shares: where it lives, when it shows, its layout."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Scatter"

    @classmethod
    def poll(cls, context):
        return surface_object(context) is not None

    def split_layout(self):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        return layout


def _value_row(layout, label, text, icon="NONE"):
    """A read-only value aligned like a property-split row (label right-aligned on the left)."""
    split = layout.split(factor=0.4)
    left = split.row()
    left.alignment = "RIGHT"
    left.label(text=label)
    split.label(text=text, icon=icon)


def _units(context, value, category):
    """A length or area in the scene's units."""
    us = context.scene.unit_settings
    return bpy.utils.units.to_string(us.system, category,
                                     value * us.scale_length ** (2 if category == "AREA" else 1),
                                     precision=3)


class CAPSCATTER_PT_scatter(_ScatterPanel, bpy.types.Panel):
    bl_label = "Capacity Scatter"

    def draw(self, context):
        layout = self.split_layout()
        err = native.load_error()
        if err:
            box = layout.box()
            box.alert = True
            box.label(text="Native library unavailable", icon="ERROR")
            col = box.column(align=True)
            for line in _wrap(err, 24):
                col.label(text=line)
        obj = surface_object(context)
        st = obj.capacity_scatter
        if context.object is not obj:
            layout.label(text="Result of %s" % obj.name, icon="INFO")
        col = layout.column()
        col.prop(st, "count_mode")
        if st.count_mode == "TOTAL":
            col.prop(st, "count")
        else:
            counts = result_info.group_counts(st)
            _value_row(col, "Count", "%d in all" % sum(counts) if counts else "no groups")
        col.prop(st, "seed")


class CAPSCATTER_PT_density(_ScatterPanel, bpy.types.Panel):
    bl_label = "Density"
    bl_parent_id = "CAPSCATTER_PT_scatter"

    def draw(self, context):
        layout = self.split_layout()
        obj = surface_object(context)
        st = obj.capacity_scatter
        col = layout.column()
        col.prop(st, "density_source", text="Source")
        if st.density_source == "VERTEX_GROUP":
            col.prop_search(st, "density_vertex_group", obj, "vertex_groups", text="Group")
        elif st.density_source == "COLOR":
            if getattr(obj.data, "color_attributes", None) is not None:
                col.prop_search(st, "density_color", obj.data, "color_attributes",
                                text="Color")
            else:
                col.prop(st, "density_color", text="Color")
            col.prop(st, "density_channel")
        elif st.density_source in {"ATTRIBUTE", "IMAGE"}:
            from .mask_panels import draw_source
            draw_source(col, obj, st)
        if st.density_source != "NONE":
            col.prop(st, "density_exponent")
            col.prop(st, "density_invert")
        col.prop(st, "density_feature_size")
        from .mask_panels import draw_preview
        draw_preview(col, obj, st)


class CAPSCATTER_PT_features(_ScatterPanel, bpy.types.Panel):
    bl_label = "Sharp Features"
    bl_parent_id = "CAPSCATTER_PT_scatter"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.split_layout()
        st = surface_object(context).capacity_scatter
        col = layout.column()
        col.column(heading="Keep on").prop(st, "use_features", text="Features")
        sub = col.column(heading="Source")
        sub.active = st.use_features
        sub.prop(st, "feature_sharp")
        sub.prop(st, "feature_by_angle")
        angle = sub.column()
        angle.active = st.use_features and st.feature_by_angle
        angle.prop(st, "feature_angle")
        sub.prop(st, "feature_boundary")


class CAPSCATTER_PT_surfaces(_ScatterPanel, bpy.types.Panel):
    bl_label = "Surfaces"
    bl_parent_id = "CAPSCATTER_PT_scatter"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        st = surface_object(context).capacity_scatter
        row = layout.row()
        row.template_list("CAPSCATTER_UL_surfaces", "", st, "surfaces", st,
                          "active_surface_index", rows=2)
        col = row.column(align=True)
        col.operator("capacity_scatter.surface_add", icon="ADD", text="")
        col.operator("capacity_scatter.surface_remove", icon="REMOVE", text="")
        layout = self.split_layout()
        layout.prop(st, "surface_collection")


class CAPSCATTER_PT_groups(_ScatterPanel, bpy.types.Panel):
    bl_label = "Groups"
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
        k = st.active_group_index
        if not 0 <= k < len(st.groups):
            return
        g = st.groups[k]
        layout = self.split_layout()
        col = layout.column()
        col.prop(g, "instance_type")
        if g.instance_type == "COLLECTION":
            col.prop(g, "instance_collection", text="Collection")
        else:
            col.prop(g, "instance_object", text="Object")
        col.prop(g, {"PER_GROUP": "count", "COVERAGE": "coverage"}.get(st.count_mode, "share"))
        sub = col.column()
        sub.active = not g.capacity_from_footprint
        sub.prop(g, "capacity")
        col.column(heading="From").prop(g, "capacity_from_footprint", text="Footprint")
        specs = result_info.measured_specs(st)
        if specs is not None and specs[k].footprint is not None:
            _value_row(col, "Footprint", _units(context, specs[k].footprint, "AREA"))
        each = result_info.per_instance(st, result_info.total_mass(owned_results(obj)), k)
        if each is not None:
            _value_row(col, "Area", _units(context, each[0], "AREA"))
            _value_row(col, "Spacing", _units(context, each[1], "LENGTH"))


class CAPSCATTER_PT_placement(_ScatterPanel, bpy.types.Panel):
    bl_label = "Placement"
    bl_parent_id = "CAPSCATTER_PT_groups"

    @classmethod
    def poll(cls, context):
        obj = surface_object(context)
        return obj is not None and 0 <= obj.capacity_scatter.active_group_index < \
            len(obj.capacity_scatter.groups)

    def draw(self, context):
        layout = self.split_layout()
        st = surface_object(context).capacity_scatter
        g = st.groups[st.active_group_index]
        col = layout.column(heading="Align")
        col.prop(g, "align_to_normal", text="Normal")
        col.prop(g, "random_spin", text="Spin")
        col = layout.column(align=True)
        col.prop(g, "scale_min", text="Scale Min")
        col.prop(g, "scale_max", text="Max")
        col = layout.column(heading="Scale")
        col.prop(g, "scale_to_footprint", text="Footprint")


class CAPSCATTER_PT_quality(_ScatterPanel, bpy.types.Panel):
    bl_label = "Quality"
    bl_parent_id = "CAPSCATTER_PT_scatter"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.split_layout()
        st = surface_object(context).capacity_scatter
        col = layout.column()
        col.prop(st, "tolerance")
        col.row(heading="Rounds").prop(st, "max_rounds_auto", text="Automatic")
        sub = col.column()
        sub.active = not st.max_rounds_auto
        sub.prop(st, "max_rounds")
        col.prop(st, "randomness", text="Randomness")


class CAPSCATTER_PT_run(_ScatterPanel, bpy.types.Panel):
    bl_label = "Run"
    bl_parent_id = "CAPSCATTER_PT_scatter"
    bl_options = {"HIDE_HEADER"}

    def draw(self, context):
        layout = self.layout
        obj = surface_object(context)
        st = obj.capacity_scatter
        result = owned_result(obj)
        results = owned_results(obj)
        col = layout.column(align=True)
        col.enabled = not native.load_error()
        row = col.row(align=True)
        row.scale_y = 1.4
        row.operator("capacity_scatter.scatter", text="Scatter", icon="PARTICLES").warm = False
        sub = row.row(align=True)
        sub.enabled = result is not None
        sub.operator("capacity_scatter.scatter", text="Re-scatter",
                     icon="FILE_REFRESH").warm = True
        row = col.row(align=True)
        row.operator("capacity_scatter.clear", icon="TRASH")
        row.operator("capacity_scatter.make_real", icon="OUTLINER_OB_GROUP_INSTANCE")
        if result is None:
            return
        layout.prop(st, "live", icon="BRUSH_DATA")
        problem = live.problem(obj) if st.live else None
        if problem:
            box = layout.box()
            box.alert = True
            for line in _wrap(problem, 30):
                box.label(text=line)
        if result_info.is_out_of_date(obj):
            layout.box().label(text="Out of date", icon="ERROR")
        layout = self.split_layout()
        layout.prop(st, "display", text="Display")
        n = sum(len(r.data.vertices) for r in results)
        _value_row(layout, "Result", "%d samples" % n if len(results) == 1
                   else "%d on %d surfaces" % (n, len(results)))


class CAPSCATTER_PT_viewport(_ScatterPanel, bpy.types.Panel):
    bl_label = "Viewport"
    bl_parent_id = "CAPSCATTER_PT_scatter"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.split_layout()
        st = surface_object(context).capacity_scatter
        col = layout.column()
        col.prop(st, "display_percentage")
        col.prop(st, "camera_culling", text="Culling")
        sub = col.column()
        sub.active = st.camera_culling != "NONE"
        sub.prop(st, "camera_margin")
        if st.camera_culling != "NONE" and context.scene.camera is None:
            col.label(text="No scene camera", icon="ERROR")


def _wrap(text, width):
    """Lines of at most ``width`` characters (longer words, such as paths, are broken)."""
    words, lines, line = [], [], ""
    for w in text.split():
        words += [w[i:i + width] for i in range(0, len(w), width)]
    for w in words:
        if line and len(line) + 1 + len(w) > width:
            lines.append(line)
            line = w
        else:
            line = (line + " " + w).strip()
    if line:
        lines.append(line)
    return lines


classes = (CAPSCATTER_PT_scatter, CAPSCATTER_PT_surfaces, CAPSCATTER_PT_density,
           CAPSCATTER_PT_features, CAPSCATTER_PT_groups,
           CAPSCATTER_PT_placement, CAPSCATTER_PT_quality, CAPSCATTER_PT_run,
           CAPSCATTER_PT_viewport)

register, unregister = bpy.utils.register_classes_factory(classes)
