"""Draws the add-on's panels into a recorder instead of a UILayout, to check what they show
(texts, and where each text goes) without reading pixels.

A Recorder stands in for UILayout: every call returns a child recorder, and prop/label/operator
calls are kept as Items with the column they land in:
  'left'   the label column of a property-split row (40% of the width) or the first cell of a
           split(factor=0.4)
  'check'  a checkbox's text or a drop-down's current value in the value column
  'right'  a label in the second cell of such a split
  'list'   a label in a UIList row
  'full'   a label across the whole width
"""

import bpy


class Item:
    __slots__ = ("kind", "text", "column", "prop", "data")

    def __init__(self, kind, text, column, prop=None, data=None):
        self.kind, self.text, self.column, self.prop, self.data = kind, text, column, prop, data

    def __repr__(self):
        return "Item(%s %r in %s)" % (self.kind, self.text, self.column)


class Recorder:
    def __init__(self, items, split=False, cell=None, in_list=False):
        self._items = items
        self._cell = cell              # None, 'left' or 'right' (a split's cells)
        self._in_list = in_list
        self._cells = 0
        self.use_property_split = split
        self.use_property_decorate = False
        self.enabled = True
        self.active = True
        self.alert = False
        self.alignment = "EXPAND"
        self.scale_x = self.scale_y = 1.0

    # --- sub-layouts ---------------------------------------------------------------------
    def _child(self, cell=None):
        return Recorder(self._items, self.use_property_split, cell or self._cell, self._in_list)

    def row(self, **kw):
        return self._child(self._next_cell())

    def column(self, **kw):
        return self._child(self._next_cell())

    def box(self):
        return self._child(self._next_cell())

    def split(self, factor=0.0, **kw):
        child = self._child(self._next_cell())
        child._cells = 0
        child._is_split = True
        return child

    def _next_cell(self):
        """The cell a new item of a split goes to: the first is 'left', the others 'right'."""
        if not getattr(self, "_is_split", False):
            return None
        self._cells += 1
        return "left" if self._cells == 1 else "right"

    def separator(self, **kw):
        pass

    # --- items ---------------------------------------------------------------------------
    def label(self, text="", icon="NONE", **kw):
        cell = self._next_cell() or self._cell
        column = "list" if self._in_list else (cell or "full")
        self._items.append(Item("label", text, column))

    def operator(self, idname, text=None, icon="NONE", **kw):
        self._items.append(Item("operator", text, "full"))
        return _Props()

    def prop(self, data, prop, text=None, expand=False, **kw):
        rna = data.bl_rna.properties[prop]
        label = rna.name if text is None else text
        if self._in_list:
            self._items.append(Item("prop", label if text is None else text, "list", prop, data))
            return
        if rna.type == "BOOLEAN":
            self._items.append(Item("prop", label, "check", prop, data))
        elif self.use_property_split:
            self._items.append(Item("prop", label, "left", prop, data))
            if rna.type == "ENUM" and not expand:
                value = getattr(data, prop)
                name = next(i.name for i in rna.enum_items if i.identifier == value)
                self._items.append(Item("value", name, "check", prop, data))
        else:
            self._items.append(Item("prop", label, "full", prop, data))

    def prop_search(self, data, prop, search_data, search_prop, text=None, **kw):
        rna = data.bl_rna.properties[prop]
        self._items.append(Item("prop", rna.name if text is None else text,
                                "left" if self.use_property_split else "full", prop, data))

    def template_list(self, listtype, list_id, data, propname, active_data, active_propname,
                      **kw):
        cls = getattr(bpy.types, listtype)
        ui_list = _FakeList()
        for k, item in enumerate(getattr(data, propname)):
            row = Recorder(self._items, False, None, in_list=True)
            cls.draw_item(ui_list, bpy.context, row, data, item, 0, active_data,
                          active_propname, k)


class _Props:
    def __setattr__(self, name, value):
        pass


class _FakeList:
    layout_type = "DEFAULT"


class _FakePanel:
    def __init__(self, cls, layout):
        self._cls = cls
        self.layout = layout

    def __getattr__(self, name):
        return getattr(self._cls, name).__get__(self)


def draw_panels(context, panel_classes):
    """{panel class name: [Item]} for every panel whose poll passes."""
    out = {}
    for cls in panel_classes:
        if hasattr(cls, "poll") and not cls.poll(context):
            continue
        items = []
        cls.draw(_FakePanel(cls, Recorder(items)), context)
        out[cls.__name__] = items
    return out
