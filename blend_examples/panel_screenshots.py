"""panel_screenshots.py -- pictures of the add-on's sidebar panel at Blender's default sidebar
width, for the README. Needs a window (Xvfb is fine):

    xvfb-run -a -s "-screen 0 1400x1300x24" blender --factory-startup --enable-event-simulate \
        -P blend_examples/panel_screenshots.py -- [--out-dir blend_examples/previews]

Builds a small terrain with two capacity groups, scatters it, then shows the panel in two
states and saves the sidebar region of each as a PNG:
  panel_total.png      Total count split by shares, uniform density, up to date
  panel_per_group.png  counts per group and a painted density, changed since the scatter
                       (the out-of-date hint)
The "Scatter" tab is brought up the way a user would: a click on it (simulated events). Exits 0
when both files were written, 1 otherwise (2 when the panel never showed).
"""

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(REPO, "addon"))

import bmesh  # noqa: E402
import bpy  # noqa: E402
import numpy as np  # noqa: E402

import capacity_scatter as cs  # noqa: E402


def parse():
    p = argparse.ArgumentParser(prog="panel_screenshots.py")
    p.add_argument("--out-dir", default=os.path.join(HERE, "previews"))
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    return p.parse_args(argv)


def build_scene():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    n = 24
    xs = np.linspace(-10.0, 10.0, n + 1)
    verts = [(x, y, 0.6 * np.sin(x / 3.0) * np.cos(y / 4.0)) for y in xs for x in xs]
    faces = [(j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1,
              (j + 1) * (n + 1) + i) for j in range(n) for i in range(n)]
    me = bpy.data.meshes.new("Terrain")
    me.from_pydata(verts, [], faces)
    terrain = bpy.data.objects.new("Terrain", me)
    bpy.context.scene.collection.objects.link(terrain)
    vg = terrain.vertex_groups.new(name="clearing")
    for i, (x, y, _z) in enumerate(verts):
        vg.add([i], float(min(1.0, np.hypot(x, y) / 8.0)), "REPLACE")
    rocks = []
    for name, size in (("Pebble", 0.15), ("Boulder", 0.4)):
        rme = bpy.data.meshes.new(name)
        bm = bmesh.new()
        bmesh.ops.create_icosphere(bm, subdivisions=1, radius=size)
        bm.to_mesh(rme)
        bm.free()
        rock = bpy.data.objects.new(name, rme)
        rock.location = (0.0, 0.0, -5.0)
        bpy.context.scene.collection.objects.link(rock)
        rocks.append(rock)
    cs.scatter(terrain, count=600,
               groups=[dict(name="Pebbles", instance=rocks[0], share=3.0, capacity=1.0),
                       dict(name="Rocks", instance=rocks[1], share=1.0, capacity=4.0)],
               seed=1, tolerance=1e-3)
    st = terrain.capacity_scatter
    st.count_mode = "TOTAL"
    st.count = 600
    st.active_group_index = 1
    bpy.context.view_layer.objects.active = terrain
    terrain.select_set(True)
    return terrain


def second_state(terrain):
    st = terrain.capacity_scatter
    st.count_mode = "PER_GROUP"
    st.groups[0].count = 500
    st.groups[1].count = 120
    st.density_source = "VERTEX_GROUP"
    st.density_vertex_group = "clearing"
    st.active_group_index = 0


def view3d():
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    return win, area, next(r for r in area.regions if r.type == "UI")


def save_region(path, win, area, region):
    """Screenshot the 3D view area, keep the sidebar region down to its last drawn row."""
    tmp = path + ".area.png"
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.screen.screenshot_area(filepath=tmp)
    img = bpy.data.images.load(tmp)
    w, h = img.size
    px = np.array(img.pixels[:], np.float32).reshape(h, w, 4)
    bpy.data.images.remove(img)
    os.remove(tmp)
    x0, y0 = region.x - area.x, region.y - area.y
    crop = px[y0:y0 + region.height, x0:x0 + region.width]
    background = crop[1, region.width // 2]
    panels = crop[3:, :region.width - 30]   # without the region's border and tab strip
    used = 3 + np.nonzero(np.abs(panels - background).max(axis=(1, 2)) > 0.02)[0]
    bottom = max(0, int(used.min()) - 8) if len(used) else 0
    crop = np.ascontiguousarray(crop[bottom:])
    out = bpy.data.images.new("shot", crop.shape[1], crop.shape[0], alpha=True)
    out.pixels.foreach_set(crop.ravel())
    out.filepath_raw = path
    out.file_format = "PNG"
    out.save()
    bpy.data.images.remove(out)
    print("panel_screenshots: wrote %s (%d x %d)" % (path, crop.shape[1], crop.shape[0]))


class Driver:
    def __init__(self, out_dir):
        self.out_dir = out_dir
        self.t = 0
        self.drawn = 0
        self.shots = []
        self.terrain = None
        draw = cs.panels.CAPSCATTER_PT_scatter.draw

        def counting(panel, context):
            self.drawn += 1
            return draw(panel, context)
        cs.panels.CAPSCATTER_PT_scatter.draw = counting

    def tick(self):
        self.t += 1
        win, area, region = view3d()
        if self.t == 1:
            # The sidebar over a solid background (no region overlap) crops cleanly; its
            # width is the default either way.
            bpy.context.preferences.system.use_region_overlap = False
            self.terrain = build_scene()
            area.spaces[0].show_region_ui = True
            win.event_simulate(type="ESC", value="PRESS")     # closes the splash screen
            win.event_simulate(type="ESC", value="RELEASE")
        elif self.t < 60 and not self.drawn:
            # Click down the sidebar's tab strip (its right edge) until "Scatter" is the tab.
            x = region.x + region.width - 10
            y = region.y + region.height - 12 * (self.t - 1)
            win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
            win.event_simulate(type="LEFTMOUSE", value="PRESS", x=x, y=y)
            win.event_simulate(type="LEFTMOUSE", value="RELEASE", x=x, y=y)
        elif not self.drawn:
            print("panel_screenshots: the Scatter tab never showed")
            sys.stdout.flush()
            os._exit(2)
        elif not self.shots:
            self.shots.append(os.path.join(self.out_dir, "panel_total.png"))
            self.settle = self.t + 4
        elif self.t == self.settle:
            save_region(self.shots[-1], win, area, region)
            if len(self.shots) == 1:
                second_state(self.terrain)
                self.shots.append(os.path.join(self.out_dir, "panel_per_group.png"))
                self.settle = self.t + 4
            else:
                sys.stdout.flush()
                os._exit(0 if all(os.path.isfile(p) for p in self.shots) else 1)
        for a in win.screen.areas:
            a.tag_redraw()
        return 0.25


def main():
    args = parse()
    os.makedirs(args.out_dir, exist_ok=True)
    cs.register()
    driver = Driver(os.path.abspath(args.out_dir))
    bpy.app.timers.register(driver.tick, first_interval=0.5)


if __name__ == "__main__":
    main()
