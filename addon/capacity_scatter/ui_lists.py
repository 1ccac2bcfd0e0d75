# SPDX-License-Identifier: GPL-2.0-or-later
"""UIList of capacity groups: each row names the group and says, as text that fits a narrow
sidebar, how many samples it gets (its count, or what its share of the total comes to) and
its relative capacity. The values are edited below the list."""

import bpy

from . import result_info


class CAPSCATTER_UL_groups(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname,
                  index):
        if self.layout_type not in {"DEFAULT", "COMPACT"}:
            layout.alignment = "CENTER"
            layout.label(text=item.name)
            return
        instance = (item.instance_collection if item.instance_type == "COLLECTION"
                    else item.instance_object)
        if instance is None:
            item_icon = "ERROR"
        else:
            item_icon = ("OUTLINER_COLLECTION" if item.instance_type == "COLLECTION"
                         else "OBJECT_DATA")
        split = layout.split(factor=0.6)
        split.prop(item, "name", text="", emboss=False, icon=item_icon)
        counts = result_info.group_counts(data)
        caps = result_info.capacities(data)
        row = split.row()
        row.alignment = "RIGHT"
        row.label(text="%s \u00d7%s" % (counts[index] if counts else "?",
                                          "%.3g" % caps[index] if caps else "?"))


class CAPSCATTER_UL_surfaces(bpy.types.UIList):
    """The other surfaces of a scatter (its own object is always one)."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname,
                  index):
        layout.prop(item, "object", text="", emboss=False,
                    icon="OBJECT_DATA" if item.object is not None else "ERROR")


classes = (CAPSCATTER_UL_groups, CAPSCATTER_UL_surfaces)

register, unregister = bpy.utils.register_classes_factory(classes)
