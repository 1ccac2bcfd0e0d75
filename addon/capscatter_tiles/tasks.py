# SPDX-License-Identifier: GPL-2.0-or-later
"""The work of one tile or window (a Dask task): pure functions of plain arrays.

Each function depends on its arguments only (the library is deterministic for any thread
count), so a task retried on another worker, or run in any order, gives the same bytes. The
surface arrives as a SurfaceData (vertices, triangles, density, and a digest of them); each worker
process keeps the native mesh of the last digest it saw, which changes no result.

The long tasks (a tile's sampling, a window's solve) also get the name of the run's stop event
(a dask.distributed Event the client sets to cancel): the library's progress callback looks it
up at most every STOP_POLL seconds and cancels the native call once it is set, so a cancelled
run's running tasks end within about that time (raising TaskStopped). It never changes a
result, only whether there is one.
"""

import hashlib
import os
import resource
import time

import numpy as np

from . import binding, certificate, coarse


class SurfaceData:
    """The whole surface, as shipped to the workers (once per run)."""

    def __init__(self, vertices, triangles, density=None):
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
        self.triangles = np.ascontiguousarray(triangles, dtype=np.int32).reshape(-1, 3)
        self.density = (None if density is None
                        else np.ascontiguousarray(density, dtype=np.float64).reshape(-1))
        h = hashlib.sha256(self.vertices.tobytes())
        h.update(self.triangles.tobytes())
        h.update(b"-" if self.density is None else self.density.tobytes())
        self.digest = h.hexdigest()


STOP_POLL = 0.25  # seconds between two looks at the stop event


class TaskStopped(Exception):
    """The run's stop event was set while the task ran."""


class _StopPoll:
    """The library's progress(phase, fraction) -> cancel for a task of the run whose stop event
    is called ``name`` (None: never cancels): True once the event is set, looked up at most
    every STOP_POLL seconds."""

    def __init__(self, name):
        self.name = name
        self.event = None
        self.next_look = 0.0

    def __call__(self, phase, fraction):
        now = time.monotonic()
        if self.name is None or now < self.next_look:
            return False
        self.next_look = now + STOP_POLL
        if self.event is None:
            from distributed import Event
            self.event = Event(self.name)
        return self.event.is_set()


def _stoppable(call, stop):
    """call(progress) with the stop poll of ``stop`` as the library's progress; a cancel by it
    raises TaskStopped."""
    native = binding.native()
    try:
        return call(_StopPoll(stop))
    except native.NativeError as ex:
        if ex.status == native.STATUS_CANCELLED and stop is not None:
            raise TaskStopped("stopped: the run was cancelled") from None
        raise


_mesh_cache = {}


def native_mesh(surface):
    """The native mesh of ``surface`` (kept per process for the last digest)."""
    mesh = _mesh_cache.get(surface.digest)
    if mesh is None:
        _mesh_cache.clear()
        native = binding.native()
        mesh = native.Mesh(surface.vertices, surface.triangles, surface.density)
        _mesh_cache[surface.digest] = mesh
    return mesh


def _report(started):
    """What a task says about itself besides its result: process, seconds, peak memory (KB)."""
    return {"pid": os.getpid(), "seconds": time.perf_counter() - started,
            "peak_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}


def sample_tile(surface, box, counts, capacities, seed, tolerance, threads, stop=None):
    """A tile sampled on its own: the sampler on the surface over ``box`` with ``counts`` [K]
    samples per group. Returns positions [n, 3], weights [n] (their mean removed: tiles solved
    apart agree on the gauge of the weights, see plan.py), groups [n] and the task report.
    stop: the name of the run's stop event (module notes) or None."""
    started = time.perf_counter()
    native = binding.native()
    part = native_mesh(surface).clip_box(box)
    try:
        keep = [k for k in range(len(counts)) if counts[k] > 0]
        r = _stoppable(lambda progress: native.sample(
            part, [int(counts[k]) for k in keep], [float(capacities[k]) for k in keep], seed=seed,
            tolerance=tolerance, threads=threads, progress=progress), stop)
    finally:
        part.close()
    groups = np.asarray(keep, dtype=np.int32)[r.groups]
    return {"positions": r.positions, "weights": r.weights - r.weights.mean(), "groups": groups,
            "report": _report(started)}


def solve_window(surface, box, sites, weights, targets, held, tolerance, lloyd_rounds, threads,
                 randomness=False, seed=0, stop=None):
    """capscatter_window_solve on the surface over ``box`` (randomness and seed as there):
    positions, weights and masses of the window's sites (held ones unchanged), the free
    samples' largest relative error, the report. stop: the name of the run's stop event
    (module notes) or None."""
    started = time.perf_counter()
    native = binding.native()
    part = native_mesh(surface).clip_box(box)
    try:
        pos, w, m, err = _stoppable(lambda progress: native.window_solve(
            part, sites, weights, targets, held, tolerance=tolerance, lloyd_rounds=lloyd_rounds,
            threads=threads, progress=progress, randomness=randomness, seed=seed), stop)
    finally:
        part.close()
    return {"positions": pos, "weights": w, "masses": m, "max_rel_error": err,
            "report": _report(started)}


def check_cells(surface, box, sites, weights, own, lattice, threads):
    """A check window: the masses [n] of the cells of the sites on the surface over ``box``, and
    the part of the coarse Galerkin matrix (coarse.py) of the coupled pairs whose first
    (smaller) site is its own (``own`` [n]; sites in ascending global order, so each pair of
    the whole diagram is counted by exactly one window)."""
    started = time.perf_counter()
    part = native_mesh(surface).clip_box(box)
    try:
        masses = part.rpd(sites, weights, threads=threads)[0]
        pairs, couplings = part.rpd_hessian(sites, weights, threads=threads)
    finally:
        part.close()
    own = np.asarray(own, dtype=bool)
    galerkin = coarse.galerkin_part(lattice, sites, pairs, couplings, own[pairs[:, 0]])
    return {"masses": masses, "galerkin": galerkin, "report": _report(started)}


def cell_reach(surface, box, free_box, sites, weights, own, threads):
    """A check window's part of the certificate (certificate.py): the reach of its own cells on
    the surface over ``box``, in the order of the own sites, and its power bound (step 1)."""
    started = time.perf_counter()
    part = native_mesh(surface).clip_box(box)
    try:
        reach, box_reach = part.rpd_reach(sites, weights, box=free_box, threads=threads)
    finally:
        part.close()
    bound = certificate.power_bound(weights, box_reach)
    return {"reach": reach[np.asarray(own, dtype=bool)], "bound": bound, "report": _report(started)}


def locate(surface, points, threads):
    """Closest points of the whole surface: positions, normals, faces, barycentric."""
    started = time.perf_counter()
    pos, nrm, faces, bary = native_mesh(surface).locate(points, threads=threads)
    return {"positions": pos, "normals": nrm, "faces": faces, "barycentric": bary,
            "report": _report(started)}
