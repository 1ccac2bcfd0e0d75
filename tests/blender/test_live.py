"""Live painting: with Live on, a density change re-scatters in the background by warm start
(the new density respected, far samples unmoved), and a change during a run cancels it. The
background path is driven here as the timer drives it in the UI: Live.tick."""

import threading

import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import TOL, cube_object, grid_object
from test_modal import run_windowed

CENTER = np.array([0.5, 0.5])
RADIUS = 0.35
N = 300


@pytest.fixture
def live():
    session = cs.live.session
    yield session
    session.progress = None
    session.forget_all()


def painted_ground():
    ground = grid_object("Ground", 24, 24, -1, 1, -1, 1)
    vg = ground.vertex_groups.new(name="dens")
    vg.add(list(range(len(ground.data.vertices))), 1.0, "REPLACE")
    rock = cube_object("Rock")
    cs.scatter(ground, count=N, density=("VERTEX_GROUP", "dens"),
               groups=[dict(instance=rock)], tolerance=TOL, seed=1)
    return ground, vg, rock


def stroke(ground, vg, weight):
    """Paint ``weight`` into the disc around CENTER (a weight-paint stroke's result)."""
    co = np.array([v.co[:2] for v in ground.data.vertices])
    inside = np.nonzero(np.linalg.norm(co - CENTER, axis=1) < RADIUS)[0]
    vg.add([int(i) for i in inside], weight, "REPLACE")
    ground.data.update()
    bpy.context.view_layer.update()      # the depsgraph handler notices the change


def samples(ground):
    return cs.instancing.read_points(cs.api.current_result(ground, bpy.context.scene))


def assert_density_respected(ground, d, exponent=1.0):
    """The stored samples' cells, evaluated again on the surface as it is painted now, hit
    their capacities."""
    surf = cs.density.read_surface(ground, bpy.context.evaluated_depsgraph_get(),
                                   "VERTEX_GROUP", "dens", exponent=exponent)
    mesh = cs.native.Mesh(surf.vertices, surf.triangles, surf.density)
    try:
        masses = mesh.rpd(surf.frame_points(d["local"]), d["weight"].astype(float))[0]
    finally:
        mesh.close()
    cap = d["capacity"].astype(float)
    assert np.max(np.abs(masses - cap) / cap) <= 2 * TOL + 1e-4


def test_a_density_change_rescatters_by_warm_start(live):
    ground, vg, rock = painted_ground()
    ground.capacity_scatter.live = True
    before = samples(ground)
    stroke(ground, vg, 0.3)
    state = live.states[ground.as_pointer()]
    assert state.changed_at is not None
    assert live.wait(60)
    assert [o for o, _ in state.runs] == ["applied"], state.error
    after = samples(ground)
    assert_density_respected(ground, after)
    # Fewer samples in the lighter disc, the same ids, the far ones where they were.
    inside = lambda d: np.linalg.norm(d["local"][:, :2] - CENTER, axis=1) < RADIUS
    assert inside(after).sum() < inside(before).sum()
    order = np.argsort(after["id"])
    assert np.array_equal(after["id"][order], np.sort(before["id"]))
    moved = np.linalg.norm(after["local"][order] - before["local"][np.argsort(before["id"])],
                           axis=1)
    spacing = np.sqrt(2.0 * (4.0 / N) / np.sqrt(3.0))
    far = np.linalg.norm(before["local"][np.argsort(before["id"])][:, :2] - CENTER,
                         axis=1) > RADIUS + 3 * spacing
    assert far.sum() > N / 3
    assert np.max(moved[far]) < 0.1 * spacing
    # An update that changes no input (moving the surface) runs nothing.
    ground.location.x += 1.0
    bpy.context.view_layer.update()
    live.notice(ground)
    assert live.wait(60)
    assert [o for o, _ in state.runs] == ["applied"]
    # After an undo (every object replaced) the scatter is followed by name; its inputs decide.
    cs.live._on_undo()
    assert live.states[ground.as_pointer()] is state and state.changed_at is not None
    assert live.wait(60)
    assert [o for o, _ in state.runs] == ["applied"]
    # A density setting is a change too (noticed at the next tick).
    ground.capacity_scatter.density_exponent = 2.0
    live.tick()
    assert state.changed_at is not None
    assert live.wait(60)
    assert [o for o, _ in state.runs] == ["applied", "applied"], state.error
    assert_density_respected(ground, samples(ground), exponent=2.0)
    assert state.runs[-1][1].warm.get("faces") is not None   # placed as the last run left them
    # A Scatter replaces the result: the next live run starts from that one, searched for.
    cs.scatter(ground, count=N, density=("VERTEX_GROUP", "dens"), groups=[dict(instance=rock)],
               tolerance=TOL, seed=5, density_exponent=2.0)
    stroke(ground, vg, 0.8)
    assert live.wait(60)
    assert [o for o, _ in state.runs][-1] == "applied" and len(state.runs) == 3, state.error
    assert state.runs[-1][1].warm.get("faces") is None
    assert_density_respected(ground, samples(ground), exponent=2.0)


def test_a_second_change_during_a_run_cancels_it(live):
    ground, vg, rock = painted_ground()
    ground.capacity_scatter.live = True
    gate = threading.Event()
    live.progress = lambda phase, fraction: gate.wait(30)   # holds the run at its first report
    state = live.states[ground.as_pointer()]
    stroke(ground, vg, 0.3)
    state.changed_at -= cs.live.DEBOUNCE                    # the quiet period is over
    live.tick()
    first = state.job
    assert first is not None and not first.done
    stroke(ground, vg, 0.6)                                 # during the run
    assert first.cancel_requested
    live.progress = None
    gate.set()
    assert live.wait(60)
    assert [o for o, _ in state.runs] == ["cancelled", "applied"], state.error
    assert state.runs[0][1] is first and first.cancelled
    after = samples(ground)
    assert_density_respected(ground, after)   # the second density, painted last


def test_live_off_and_a_scatter_without_result(live):
    ground = grid_object("Ground", 4, 4, -1, 1, -1, 1)
    ground.capacity_scatter.live = True        # no result to start from: said, nothing runs
    assert "nothing to re-scatter" in cs.live.problem(ground)
    ground.capacity_scatter.live = False
    assert ground.as_pointer() not in live.states


@pytest.mark.windowed
def test_live_in_a_window_follows_a_weight_paint_change():
    result, proc = run_windowed("live_session.py", "LIVE_RESULT", timeout=300)
    assert result["ok"], result
    assert proc.returncode == 0
