"""Run in a *windowed* Blender (under Xvfb) by test_panel_fit.py: draws the add-on's panels
(through layout_recorder) in several states and checks every text against the room Blender
gives it at the sidebar's real width and UI scale. Prints PANEL_FIT {json}.

Room, with u = 20 * UI scale pixels and W the sidebar region's width (its tab strip and the
panel margins take 3u; measured at the default width: a property-split label of 65 px shows,
67 px is cut; a checkbox text of 78 px shows, 85 px is cut):
  left   0.4 (W - 3u)           label column of a property-split row
  check  0.6 (W - 3u) - u       checkbox text, drop-down value (after the box or the arrow)
  right  0.6 (W - 3u) - 0.4u    a value shown as text next to a label
  full   W - 4u                 a label across the panel (with its icon)
  list   0.4 (W - 4.5u) - 0.4u  the text after a group's name in the list (the list leaves
                                1.5u for its buttons)
A number field inside a list row is reported too: at this width it is a blank box."""

import importlib.util
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "addon"))

import blf  # noqa: E402
import bpy  # noqa: E402

import capacity_scatter as cs  # noqa: E402
from layout_recorder import draw_panels  # noqa: E402

spec = importlib.util.spec_from_file_location(
    "panel_screenshots", os.path.join(ROOT, "blend_examples", "panel_screenshots.py"))
shots = importlib.util.module_from_spec(spec)
spec.loader.exec_module(shots)


def room(width, scale):
    u = 20.0 * scale
    inner = width - 3.0 * u
    return {"left": 0.4 * inner, "check": 0.6 * inner - u, "right": 0.6 * inner - 0.4 * u,
            "full": width - 4.0 * u, "list": 0.4 * (width - 4.5 * u) - 0.4 * u}


def check(state, context, problems, seen):
    win = context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "UI")
    scale = context.preferences.system.ui_scale
    limits = room(region.width, scale)
    blf.size(0, context.preferences.ui_styles[0].widget_label.points * scale)
    for panel, items in draw_panels(context, cs.panels.classes).items():
        for it in items:
            if it.column == "list" and it.kind == "prop" and \
                    it.data.bl_rna.properties[it.prop].type in {"INT", "FLOAT"}:
                problems.append([state, panel, "number field in a list row", it.prop])
                continue
            if it.kind == "operator" or not it.text:
                continue
            width = blf.dimensions(0, it.text)[0]
            seen.append([state, panel, it.column, it.text, round(width, 1)])
            if it.column != "list" or it.kind == "label":
                if width > limits[it.column]:
                    problems.append([state, panel, "cut", it.column, it.text, round(width, 1),
                                     round(limits[it.column], 1)])
    return region.width, scale


def states(terrain):
    st = terrain.capacity_scatter
    yield "total"
    shots.second_state(terrain)
    yield "per_group"
    st.density_source = "COLOR"
    st.density_color = "paint"
    st.density_channel = "VALUE"
    coll = bpy.data.collections.new("Pebbles")
    bpy.context.scene.collection.children.link(coll)
    coll.objects.link(bpy.data.objects["Pebble"])
    st.groups[0].instance_type = "COLLECTION"
    st.groups[0].instance_collection = coll
    st.use_features = True
    st.feature_by_angle = True
    st.feature_boundary = True
    yield "color_collection"
    bpy.context.view_layer.objects.active = st.result
    yield "result_active"
    bpy.context.view_layer.objects.active = terrain
    cs.native._lib = None
    cs.native._load_error = None
    os.environ["CAPSCATTER_LIBRARY"] = "/nonexistent/libcapscatter.so"
    yield "library_missing"


def run():
    cs.register()
    terrain = shots.build_scene()
    terrain.data.color_attributes.new("paint", "BYTE_COLOR", "CORNER")
    problems, seen = [], []
    size = None
    for state in states(terrain):
        size = check(state, bpy.context, problems, seen)
    print("PANEL_FIT " + json.dumps(dict(problems=problems, seen=seen, width=size[0],
                                         scale=size[1])))
    sys.stdout.flush()
    os._exit(0)


state = {"t": 0}


def tick():
    state["t"] += 1
    if state["t"] == 1:   # open the sidebar; it has its default width once drawn
        for area in bpy.context.window_manager.windows[0].screen.areas:
            if area.type == "VIEW_3D":
                area.spaces[0].show_region_ui = True
                area.tag_redraw()
        return 0.5
    try:
        run()
    except Exception:
        import traceback
        traceback.print_exc()
        sys.stdout.flush()
        os._exit(1)


bpy.app.timers.register(tick, first_interval=0.5)
