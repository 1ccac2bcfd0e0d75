"""Run in a *windowed* Blender (under Xvfb) by test_live.py: Live mode driven by Blender's own
event loop -- the timer Live registers, the depsgraph handler, weight paint mode:
  1. Live turned on, the surface in weight paint mode, a disc of its vertex group repainted;
  2. without any call into the add-on (it is only watched), the result is replaced by one
     whose samples lie less in the lighter disc, with the same ids.
Prints LIVE_RESULT <json>; exits 0 when every check holds (1 otherwise, 3 on timeout)."""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from conftest import clear_data, grid_object  # noqa: E402
from timer_session import Session  # noqa: E402

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import capacity_scatter as cs  # noqa: E402

cs.register()
clear_data()
ground = grid_object("Ground", 24, 24, -1, 1, -1, 1)
vg = ground.vertex_groups.new(name="dens")
vg.add(list(range(len(ground.data.vertices))), 1.0, "REPLACE")
cs.scatter(ground, count=300, density=("VERTEX_GROUP", "dens"), tolerance=1e-3, seed=1)
state = {"step": 0}
checks = {}
session = Session("LIVE_RESULT", max_ticks=1200, fields=lambda: dict(checks=checks))


def _result_points():
    return cs.instancing.read_points(ground.capacity_scatter.result)


def _inside(points):
    return int((np.linalg.norm(points["local"][:, :2] - [0.5, 0.5], axis=1) < 0.35).sum())


def _finish():
    session.finish(all(checks.values()))


def _tick():
    if state["step"] == 0:
        bpy.context.view_layer.objects.active = ground
        ground.select_set(True)
        bpy.ops.object.mode_set(mode="WEIGHT_PAINT")
        ground.capacity_scatter.live = True
        state["before"] = _result_points()
        co = np.array([v.co[:2] for v in ground.data.vertices])
        disc = np.nonzero(np.linalg.norm(co - [0.5, 0.5], axis=1) < 0.35)[0]
        vg.add([int(i) for i in disc], 0.3, "REPLACE")
        ground.data.update()
        state["step"] = 1
    elif state["step"] == 1:
        live = cs.live.session.states.get(ground.as_pointer())
        if live is not None and live.runs or cs.live.problem(ground):
            after, before = _result_points(), state["before"]
            checks["no_problem"] = cs.live.problem(ground) is None
            checks["applied"] = [o for o, _ in live.runs] == ["applied"]
            checks["fewer_in_disc"] = _inside(after) < _inside(before)
            checks["same_ids"] = sorted(after["id"].tolist()) == sorted(before["id"].tolist())
            checks["still_painting"] = bpy.context.mode == "PAINT_WEIGHT"
            _finish()


session.start(_tick)
