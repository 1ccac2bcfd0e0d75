"""Run in a *windowed* Blender (under Xvfb) by test_modal.py: the modal Scatter with real
window events, trying to break it --
  1. Scatter clicked again while a run is going: refused with a report, one result at the end;
  2. the finished run is not the operator the redo panel would re-run synchronously;
  3. the surface deleted while its run is going: a report, no traceback, nothing created.
Prints JOB_RESULT <json>; exits 0 when every check holds (1 otherwise, 3 on timeout). Blender
prints an operator's reports on stdout only when called from Python or when it finishes;
the modal run's error report is read from the Info editor."""

import os
import sys
import threading

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from conftest import clear_data, scatter_scene  # noqa: E402
from timer_session import Session  # noqa: E402

import bpy  # noqa: E402

import capacity_scatter as cs  # noqa: E402

cs.register()
clear_data()
plane, _ = scatter_scene(3000)
st = plane.capacity_scatter
st.tolerance = 1e-3
state = {"step": 0, "cleanups": 0}
checks = {}
session = Session("JOB_RESULT", max_ticks=3000, fields=lambda: dict(checks=checks))

Op = cs.operators.CAPSCATTER_OT_scatter
_cleanup = Op._cleanup


def _logged_cleanup(self, context):
    state["cleanups"] += 1
    return _cleanup(self, context)


Op._cleanup = _logged_cleanup


def _override():
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    return dict(window=win, area=area, region=region, object=plane, active_object=plane)


def _invoke():
    """The operator's return set; an error report (raised by bpy.ops) counts as CANCELLED."""
    try:
        with bpy.context.temp_override(**_override()):
            return sorted(bpy.ops.capacity_scatter.scatter("INVOKE_DEFAULT"))
    except RuntimeError:
        return ["CANCELLED"]


def _reports():
    """The window manager's reports (what the Info editor lists), through the clipboard."""
    win = bpy.context.window_manager.windows[0]
    area = win.screen.areas[0]
    old = area.type
    area.type = "INFO"
    try:
        region = next(r for r in area.regions if r.type == "WINDOW")
        with bpy.context.temp_override(window=win, area=area, region=region):
            bpy.ops.info.select_all(action="SELECT")
            bpy.ops.info.report_copy()
    finally:
        area.type = old
    return bpy.context.window_manager.clipboard.splitlines()


def _workers():
    return sum(1 for t in threading.enumerate() if t.name == "capacity_scatter")


def _finish():
    session.finish(all(checks.values()))


def _tick():
    step = state["step"]
    if step == 0:
        checks["first_runs"] = _invoke() == ["RUNNING_MODAL"]
        checks["second_refused"] = _invoke() == ["CANCELLED"]
        checks["one_worker"] = _workers() == 1
        state["step"] = 1
    elif step == 1 and state["cleanups"] >= 1:
        results = [o.name for o in bpy.data.objects if o.name.startswith("Ground_scatter")]
        checks["one_result"] = results == ["Ground_scatter"] and st.result is not None and \
            len(st.result.data.vertices) == 3000
        # What the redo panel would re-run: the last operator that is registered and pushed an
        # undo step (WM_operator_last_redo).
        redo = [op.bl_idname for op in bpy.context.window_manager.operators
                if {"REGISTER", "UNDO"} <= set(op.bl_options)]
        checks["not_for_redo"] = not redo or redo[-1] != "CAPACITY_SCATTER_OT_scatter"
        checks["registered_for_repeat"] = any(
            op.bl_idname == "CAPACITY_SCATTER_OT_scatter"
            for op in bpy.context.window_manager.operators)
        state["objects"] = sorted(o.name for o in bpy.data.objects)
        checks["third_runs"] = _invoke() == ["RUNNING_MODAL"]
        # In the same tick: the modal operator sees its job's end only at its next event.
        bpy.data.objects.remove(plane)
        state["step"] = 3
    elif step == 3 and state["cleanups"] >= 2:
        checks["deleted_reported"] = any(
            "'Ground' was deleted while it was being scattered" in r for r in _reports())
        expect = [n for n in state["objects"] if n != "Ground"]
        checks["nothing_created"] = sorted(o.name for o in bpy.data.objects) == expect
        _finish()


session.start(_tick)
