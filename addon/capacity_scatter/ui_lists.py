# SPDX-License-Identifier: GPL-2.0-or-later
"""UIList of capacity groups."""

import bpy


class CAPSCATTER_UL_groups(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname,
                  index):
        settings = data
        if self.layout_type in {"DEFAULT", "COMPACT"}:
            row = layout.row(align=True)
            inst_icon = "OUTLINER_COLLECTION" if item.instance_type == "COLLECTION" else "OBJECT_DATA"
            missing = (item.instance_collection if item.instance_type == "COLLECTION"
                       else item.instance_object) is None
            row.prop(item, "name", text="", emboss=False, icon="ERROR" if missing else inst_icon)
            sub = row.row(align=True)
            sub.scale_x = 0.6
            if settings.count_mode == "PER_GROUP":
                sub.prop(item, "count", text="")
            else:
                sub.prop(item, "share", text="")
            sub.prop(item, "capacity", text="")
        else:
            layout.alignment = "CENTER"
            layout.label(text=item.name)


classes = (CAPSCATTER_UL_groups,)

register, unregister = bpy.utils.register_classes_factory(classes)
