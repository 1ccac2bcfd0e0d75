# SPDX-License-Identifier: GPL-2.0-or-later
"""Live painting: with Live on, a change of a scatter's density (a weight or vertex paint
stroke, a density or mask setting) re-scatters it in the background by a warm start from its
result, so the samples away from the edit keep their places.

A depsgraph update of a live scatter's surfaces (their geometry, a paint stroke), or a change
of its sampling settings (result_info.inputs_signature, compared at every tick), marks the
scatter changed. Once no change came for DEBOUNCE seconds the scatter is prepared as Re-scatter does
(api.prepare on the main thread); if its inputs (settings, density values, surfaces) are those
of its result, nothing runs. Otherwise the sampler runs in a worker thread, warm-started from
the last live run's samples with their triangles and barycentrics when the surfaces' triangles
are the same (capscatter_sample_located: no search), else from the result objects. A change
during a run cancels it (a new run follows the next quiet period); a run that ends is applied
on the main thread like a Scatter.

Everything happens in ``Live.tick``, which a timer calls every TICK seconds while Blender's
event loop runs; a background script (a test) calls ``tick`` itself."""

import hashlib
import threading
import time

import bpy
import numpy as np

from . import api, result_info
from .ownership import owned_results, settings_surfaces

DEBOUNCE = 0.3   # seconds without a change before a live run starts
TICK = 0.1       # seconds between the timer's calls of tick


def _fingerprint(job):
    """What decides a live run's samples: the settings, the surfaces and their density."""
    h = hashlib.blake2b(digest_size=16)
    h.update(result_info.inputs_signature(job.source.capacity_scatter).encode())
    s = job.surface
    for a in (s.vertices, s.triangles, s.density if s.density is not None else np.ones(1),
              s.feature_edges if s.feature_edges is not None else np.zeros(1)):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


class _State:
    """One live scatter: its owner, the pending change, the running job, and what its result
    was made from (fingerprint) with the samples' locations (located: dict or None)."""

    def __init__(self, owner):
        self.owner = owner
        self.name = owner.name
        self.changed_at = None
        self.job = None
        self.thread = None
        self.started_at = None
        self.fingerprint = None
        self.signature = None
        self.located = None
        self.error = None
        self.runs = []       # (outcome, job) of finished runs, for the panel and tests


def _located_warm(job, located):
    """The warm start from the last live run's samples (positions recomputed from their
    triangles and barycentrics on the current surfaces), when the surfaces' triangles and the
    counts are the same and the results still hold those samples (job.warm, read from them,
    has their ids at those positions: nothing else replaced them); else None."""
    if located is None or job.warm is None or job.warm.get("ids") is None \
            or not np.array_equal(located["triangles"], job.surface.triangles) \
            or list(located["counts"]) != list(job.counts) \
            or len(job.warm["ids"]) != len(located["ids"]):
        return None
    v, t = job.surface.vertices, job.surface.triangles[located["faces"]]
    u, w = located["barycentric"][:, 0:1], located["barycentric"][:, 1:2]
    pos = ((1.0 - u - w) * v[t[:, 0]] + u * v[t[:, 1]]) + w * v[t[:, 2]]
    order = np.argsort(job.warm["ids"], kind="stable")
    where = np.searchsorted(job.warm["ids"][order], located["ids"])
    where = np.minimum(where, len(order) - 1)
    stored = order[where]
    if not np.array_equal(job.warm["ids"][stored], located["ids"]):
        return None
    diag = np.linalg.norm(v.max(axis=0) - v.min(axis=0))
    if np.max(np.linalg.norm(job.warm["positions"][stored] - pos, axis=1)) > 1e-5 * diag:
        return None
    return {"positions": pos, "weights": located["weights"], "groups": located["groups"],
            "ids": located["ids"], "faces": located["faces"],
            "barycentric": located["barycentric"]}


class Live:
    """The live scatters of the session, keyed by their owner's as_pointer()."""

    def __init__(self, clock=time.monotonic):
        self.clock = clock
        self.states = {}
        # Optional callable(phase, fraction) the runs report to from their worker thread
        # (its return value is ignored: a run is cancelled by a change).
        self.progress = None

    # --- changes (main thread) -------------------------------------------------------------
    def watch(self, owner):
        """Start following ``owner`` (Live turned on): its result stands for its current
        inputs, so only a later change runs."""
        state = self.states.setdefault(owner.as_pointer(), _State(owner))
        state.owner = owner
        state.signature = result_info.inputs_signature(owner.capacity_scatter)
        try:
            state.fingerprint = _fingerprint(self._prepare(owner))
        except api.ScatterError as ex:
            state.error = str(ex)

    def forget(self, owner):
        """Stop following ``owner`` (Live turned off); a run going is cancelled."""
        self._stop(self.states.pop(owner.as_pointer(), None))

    def forget_all(self):
        for state in list(self.states.values()):
            self._stop(state)
        self.states.clear()

    @staticmethod
    def _stop(state):
        if state is not None and state.job is not None:
            state.job.cancel_requested = True
            state.thread.join()
            state.job.release()
            state.job = None

    def notice(self, owner):
        """A change of ``owner``'s inputs: (re)start the quiet period, cancel a run."""
        state = self.states.get(owner.as_pointer())
        if state is None:
            return
        state.changed_at = self.clock()
        if state.job is not None:
            state.job.cancel_requested = True

    def notice_updates(self, depsgraph):
        """notice() every live scatter one of whose surfaces the depsgraph updated (its
        geometry, or its settings: not only its transform, which the result follows)."""
        updated = set()
        for u in depsgraph.updates:
            idb = getattr(u.id, "original", u.id)
            if isinstance(idb, bpy.types.Object) and not (u.is_updated_transform
                                                         and not u.is_updated_geometry):
                updated.add(idb.as_pointer())
        if not updated:
            return
        for state in list(self.states.values()):
            try:
                surfaces = settings_surfaces(state.owner)
            except ReferenceError:
                continue
            if any(o.as_pointer() in updated for o in surfaces):
                self.notice(state.owner)

    # --- the loop (main thread) ------------------------------------------------------------
    def busy(self):
        return any(s.job is not None or s.changed_at is not None for s in self.states.values())

    def tick(self):
        """Notice changed settings, finish ended runs, start runs whose quiet period is over.
        Returns the seconds until the next call (None: no live scatter left)."""
        for key, state in list(self.states.items()):
            try:
                signature = result_info.inputs_signature(state.owner.capacity_scatter)
            except ReferenceError:
                self.states.pop(key)
                continue
            if signature != state.signature:
                state.signature = signature
                self.notice(state.owner)
            if state.job is not None and state.job.done:
                self._finish(state)
            if state.job is None and state.changed_at is not None and \
                    self.clock() - state.changed_at >= DEBOUNCE:
                state.changed_at = None
                self._start(state)
        return TICK if self.states else None

    def wait(self, timeout=60.0):
        """Tick until no run is pending or going (for scripts and tests); True when idle."""
        end = time.monotonic() + timeout
        while self.busy() and time.monotonic() < end:
            self.tick()
            time.sleep(0.01)
        return not self.busy()

    def _prepare(self, owner, warm=True):
        from .operators import job_from_settings
        return job_from_settings(bpy.context, owner, warm)

    def _start(self, state):
        try:
            job = self._prepare(state.owner)
        except api.ScatterError as ex:
            state.error = str(ex)
            return
        fingerprint = _fingerprint(job)
        if fingerprint == state.fingerprint:
            return
        located = _located_warm(job, state.located)
        if located is not None:
            job.warm = located
        try:
            job.claim()
        except api.ScatterError as ex:     # a Scatter of the panel is running: try again
            state.error = str(ex)
            state.changed_at = self.clock()
            return
        job.live_fingerprint = fingerprint
        state.job, state.started_at, state.error = job, self.clock(), None
        report = self.progress
        state.thread = threading.Thread(
            target=job.run, args=(None if report is None else
                                  (lambda phase, fraction: report(phase, fraction) and False),),
            name="capacity_scatter_live", daemon=True)
        state.thread.start()

    def _finish(self, state):
        job, state.job = state.job, None
        state.thread.join()
        job.release()
        if job.cancelled:
            state.runs.append(("cancelled", job))
            return
        from .operators import finish_job
        try:
            finish_job(job)
        except api.ScatterError as ex:
            state.error = str(ex)
            state.runs.append(("failed", job))
            return
        r = job.result
        state.fingerprint = job.live_fingerprint
        state.located = {"triangles": job.surface.triangles, "counts": list(job.counts),
                         "faces": r.faces, "barycentric": r.barycentric, "weights": r.weights,
                         "groups": r.groups, "ids": job.ids}
        state.runs.append(("applied", job))
        del state.runs[:-8]


session = Live()


def _tick_timer():
    return session.tick()


@bpy.app.handlers.persistent
def _on_depsgraph(scene, depsgraph):
    if session.states:
        session.notice_updates(depsgraph)


@bpy.app.handlers.persistent
def _on_load(*_args):
    session.forget_all()
    for obj in bpy.data.objects:
        st = getattr(obj, "capacity_scatter", None)
        if st is not None and st.live and owned_results(obj):
            set_live(obj, True)


def problem(owner):
    """Why the last live run of ``owner`` did not apply, or None."""
    state = session.states.get(owner.as_pointer())
    return state.error if state is not None else None


@bpy.app.handlers.persistent
def _on_undo(*_args):
    """Undo and redo replace every object: follow the live scatters by name, and let their
    inputs decide whether a run is due (an undone stroke changes the density back)."""
    states = list(session.states.values())
    session.states.clear()
    for state in states:
        obj = bpy.data.objects.get(state.name)
        st = getattr(obj, "capacity_scatter", None)
        if st is None or not st.live:
            continue
        state.owner = obj
        session.states[obj.as_pointer()] = state
        session.notice(obj)


def set_live(owner, on):
    """Live turned on or off for ``owner`` (the property's update)."""
    if on:
        session.watch(owner)
        if not bpy.app.timers.is_registered(_tick_timer):
            bpy.app.timers.register(_tick_timer, first_interval=TICK)
    else:
        session.forget(owner)


_HANDLERS = (("depsgraph_update_post", _on_depsgraph), ("load_post", _on_load),
             ("undo_post", _on_undo), ("redo_post", _on_undo))


def register():
    for name, fn in _HANDLERS:
        getattr(bpy.app.handlers, name).append(fn)


def unregister():
    for name, fn in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn in handlers:
            handlers.remove(fn)
    if bpy.app.timers.is_registered(_tick_timer):
        bpy.app.timers.unregister(_tick_timer)
    session.forget_all()
