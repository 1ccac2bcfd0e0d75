"""Run in a *windowed* Blender (under Xvfb) by test_modal.py: opens the 3D view's sidebar and
draws the add-on's panels through several states (uniform, vertex group, color attribute,
coverage counts, with a result, Live on, with the result object active, with the library
missing). Prints the panels
drawn; Python errors in draw() go to stderr as tracebacks."""

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from conftest import clear_data, cube_object, grid_object  # noqa: E402

import bpy  # noqa: E402

import capacity_scatter as cs  # noqa: E402

cs.register()
# A fresh sidebar shows its first tab ("Item"); put the panels there so they are drawn.
for cls in reversed(cs.panels.classes):   # children before their parent
    bpy.utils.unregister_class(cls)
for cls in cs.panels.classes:
    cls.bl_category = "Item"
    bpy.utils.register_class(cls)
drawn = []


def _counting(orig, name):
    def draw(self, context):
        drawn.append(name)
        return orig(self, context)
    return draw


for cls in cs.panels.classes:
    cls.draw = _counting(cls.draw, cls.__name__)

clear_data()
plane = grid_object("Ground", 10, 10, -5, 5, -5, 5)
rock = cube_object("Rock")
plane.vertex_groups.new(name="w")
plane.data.color_attributes.new("paint", "BYTE_COLOR", "CORNER")
st = plane.capacity_scatter
g = st.groups.add()
g.name = "rock"
g.instance_object = rock
bpy.context.view_layer.objects.active = plane
state = {"t": 0}


def tick():
    state["t"] += 1
    t = state["t"]
    for area in bpy.context.window_manager.windows[0].screen.areas:
        if area.type == "VIEW_3D":
            area.spaces[0].show_region_ui = True
            area.tag_redraw()
    if t == 4:
        st.density_source = "VERTEX_GROUP"
        st.density_vertex_group = "w"
    elif t == 8:
        st.density_source = "COLOR"
        st.density_color = "paint"
        st.count_mode = "PER_GROUP"
    elif t == 10:
        st.count_mode = "COVERAGE"     # counts from the footprint and the area, at each draw
        g.coverage = 0.3
        g.capacity_from_footprint = True
    elif t == 12:
        cs.scatter(plane, count=50, groups=[dict(instance=rock)])
        bpy.context.view_layer.objects.active = plane
    elif t == 14:
        st.live = True
    elif t == 16:
        bpy.context.view_layer.objects.active = st.result
    elif t == 20:
        cs.native._lib = None
        cs.native._load_error = None
        os.environ["CAPSCATTER_LIBRARY"] = "/nonexistent/libcapscatter.so"
    elif t == 24:
        print("PANEL_RESULT " + json.dumps(dict(drawn=sorted(set(drawn)), draws=len(drawn),
                                               load_error=cs.native.load_error())))
        sys.stdout.flush()
        os._exit(0)
    return 0.2


bpy.app.timers.register(tick, first_interval=0.5)
