"""What the sidebar panel says (drawn into layout_recorder, background mode): the per-group sum
in Per Group mode, each instance's area and spacing in scene units, the out-of-date hint."""

import math

import bpy
import pytest

import capacity_scatter as cs
from conftest import TOL, cube_object, grid_object
from layout_recorder import draw_panels


def texts(obj, panel):
    bpy.context.view_layer.objects.active = obj
    items = draw_panels(bpy.context, cs.panels.classes)
    return [(it.column, it.text) for it in items.get(panel, [])]


def value_of(obj, panel, label):
    """The text shown right of ``label`` in a read-only row of ``panel``."""
    shown = texts(obj, panel)
    for (col, text), nxt in zip(shown, shown[1:]):
        if col == "left" and text == label and nxt[0] == "right":
            return nxt[1]
    return None


@pytest.fixture
def scattered():
    plane = grid_object("Ground", 8, 8, -1, 1, -1, 1)        # 2 x 2 = 4 square units
    small, big = cube_object("Small"), cube_object("Big")
    cs.scatter(plane, groups=[dict(instance=small, count=100, capacity=1.0),
                              dict(instance=big, count=25, capacity=4.0)],
               tolerance=TOL, seed=1)
    return plane


def test_per_group_mode_shows_the_sum_of_the_groups(scattered):
    st = scattered.capacity_scatter
    st.count_mode = "PER_GROUP"
    st.count = 999
    st.groups[0].count = 30
    st.groups[1].count = 50
    assert value_of(scattered, "CAPSCATTER_PT_scatter", "Count") == "80 in all"
    assert ("check", "Per Group") in texts(scattered, "CAPSCATTER_PT_scatter")
    # The list shows each group's count and capacity as text.
    assert ("list", "30 \u00d71") in texts(scattered, "CAPSCATTER_PT_groups")
    assert ("list", "50 \u00d74") in texts(scattered, "CAPSCATTER_PT_groups")
    st.count_mode = "TOTAL"
    st.count = 301
    st.groups[0].share = 2.0
    st.groups[1].share = 1.0
    assert ("list", "201 \u00d71") in texts(scattered, "CAPSCATTER_PT_groups")


def test_area_and_spacing_per_instance_in_scene_units(scattered):
    st = scattered.capacity_scatter
    st.active_group_index = 1
    area = 4.0 * 4.0 / (100 * 1.0 + 25 * 4.0)                 # 0.08 for a capacity-4 rock
    spacing = math.sqrt(2.0 * area / math.sqrt(3.0))
    units = bpy.context.scene.unit_settings
    units.system = "METRIC"
    units.scale_length = 1.0
    assert value_of(scattered, "CAPSCATTER_PT_groups", "Area") == \
        bpy.utils.units.to_string("METRIC", "AREA", area, precision=3)
    assert value_of(scattered, "CAPSCATTER_PT_groups", "Spacing") == \
        bpy.utils.units.to_string("METRIC", "LENGTH", spacing, precision=3)
    assert value_of(scattered, "CAPSCATTER_PT_groups", "Area") == "800 cm²"
    # A scene scale of 2 m per unit: twice the lengths, four times the areas.
    units.scale_length = 2.0
    assert value_of(scattered, "CAPSCATTER_PT_groups", "Area") == \
        bpy.utils.units.to_string("METRIC", "AREA", 4 * area, precision=3)
    # Predicted live from the current counts: doubling group 0 shrinks every cell.
    units.scale_length = 1.0
    st.groups[0].count = 300
    area = 4.0 * 4.0 / (300 * 1.0 + 25 * 4.0)
    assert value_of(scattered, "CAPSCATTER_PT_groups", "Area") == \
        bpy.utils.units.to_string("METRIC", "AREA", area, precision=3)


def test_out_of_date_hint(scattered):
    st = scattered.capacity_scatter

    def hinted():
        return ("full", "Out of date") in texts(scattered, "CAPSCATTER_PT_run")

    assert not hinted()
    st.groups[0].random_spin = 0.25          # instancing: rebuilt at once, not stale
    st.display = "POINTS"
    assert not hinted()
    st.groups[1].capacity = 2.0
    assert hinted()
    st.groups[1].capacity = 4.0
    assert not hinted()
    st.seed = 7
    assert hinted()
    with bpy.context.temp_override(object=scattered, active_object=scattered):
        assert bpy.ops.capacity_scatter.scatter() == {"FINISHED"}
    assert not hinted()
    # The same counts given as a total split by shares are the same input.
    st.count_mode = "TOTAL"
    st.count = 125
    st.groups[0].share = 4.0
    st.groups[1].share = 1.0
    assert not hinted()
    st.density_source = "VERTEX_GROUP"
    assert hinted()
    st.density_source = "NONE"
    # Moving or turning the surface: the result follows it. Scaling it changes every area.
    scattered.location = (3.0, 1.0, 0.0)
    scattered.rotation_euler = (0.0, 0.0, 1.0)
    bpy.context.view_layer.update()
    assert not hinted()
    scattered.scale = (2.0, 1.0, 1.0)
    bpy.context.view_layer.update()
    assert hinted()
