"""Run in a *windowed* Blender (under Xvfb) by test_modal.py: drives the modal Scatter operator
with real window events -- a full run, then a run cancelled with a simulated Esc -- and exits
0 if the result is right and the cancelled run changed nothing (1 otherwise, 3 on timeout)."""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from conftest import clear_data, scatter_scene, snapshot  # noqa: E402
from timer_session import Session  # noqa: E402

import bpy  # noqa: E402

import capacity_scatter as cs  # noqa: E402

cs.register()
clear_data()
plane, _ = scatter_scene(500)
st = plane.capacity_scatter
log = []
state = {"step": 0, "cleanups": 0}
# Large enough that the run lasts far longer than the window takes to deliver the Esc, and
# within the sampler's cap for the ground's 1800 triangles (65536).
CANCELLED_COUNT = 60000
session = Session("MODAL_RESULT", max_ticks=1200, fields=lambda: dict(log=log))

_cleanup = cs.operators.CAPSCATTER_OT_scatter._cleanup


def _logged_cleanup(self, context):
    job = self._job
    log.append({"cancelled": job.cancelled, "error": job.error, "phase": job.phase,
                "fraction": job.fraction})
    state["cleanups"] += 1
    return _cleanup(self, context)


cs.operators.CAPSCATTER_OT_scatter._cleanup = _logged_cleanup

_status = cs.operators.CAPSCATTER_OT_scatter._status


def _watched_status(self, context):
    state["job"] = self._job
    return _status(self, context)


cs.operators.CAPSCATTER_OT_scatter._status = _watched_status


def _override():
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    return dict(window=win, area=area, region=region, object=plane, active_object=plane)


def _tick():
    step = state["step"]
    if step == 0:
        with bpy.context.temp_override(**_override()):
            ret = bpy.ops.capacity_scatter.scatter("INVOKE_DEFAULT")
        if ret != {"RUNNING_MODAL"}:
            session.finish(False, invoke=list(ret))
        state["step"] = 1
    elif step == 1 and state["cleanups"] == 1:
        if st.result is None or len(st.result.data.vertices) != 500:
            session.finish(False, reason="first run gave no 500-sample result")
        state["snapshot"] = snapshot()
        st.count = CANCELLED_COUNT
        with bpy.context.temp_override(**_override()):
            bpy.ops.capacity_scatter.scatter("INVOKE_DEFAULT")
        state["step"] = 2
    elif step == 2 and state["cleanups"] == 2:
        session.finish(False, reason="the second run ended before it could be cancelled")
    elif step == 2 and second_run_is_optimizing():
        win = bpy.context.window_manager.windows[0]
        win.event_simulate(type="ESC", value="PRESS")
        win.event_simulate(type="ESC", value="RELEASE")
        state["step"] = 3
    elif step == 3 and state["cleanups"] == 2:
        st.count = 500   # the only change made by this script, not by the operator
        same = snapshot() == state["snapshot"]
        session.finish(same and log[-1]["cancelled"], unchanged=same)


def second_run_is_optimizing():
    """True once the second run's sampler has reported progress and is far from done: the Esc
    sent then cannot race the run's end, however slow the window's event loop is."""
    job = state.get("job")
    return job is not None and job.fraction > 0.0 and job.cancel_requested is False \
        and state["cleanups"] == 1 and job.fraction < 0.5


session.start(_tick)
