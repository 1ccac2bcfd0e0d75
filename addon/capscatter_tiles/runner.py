# SPDX-License-Identifier: GPL-2.0-or-later
"""A tiled scatter on Dask distributed: frame, plan, tiles, sweeps, check, certificate, merge
(frame.py, plan.py and certificate.py say how).

The client picks the frame and plans on its own (cuts by exact box masses), then every piece of
work is one Dask task (tasks.py): the tiles sampled apart, then a coarse step (coarse.py) and
sweeps of windows over four grids, until every cell of the merged result, checked per tile with
its halo, is within the tolerance and certified to be its cell on the whole surface. Results
are merged in tile (and window) order by the client, and every task is a pure function of its
arguments, so the output is the same bytes for any number of workers and any scheduling order,
and a task lost with a killed worker is simply run again elsewhere.

Each check's largest relative error is logged (INFO, logger "capscatter_tiles") as it is
known, so a run stopped part way still tells how far its sweeps got.
"""

import logging
import math
import time
import uuid

import numpy as np

from . import certificate, coarse, tasks
from . import frame as tile_frame
from . import plan as tile_plan

log = logging.getLogger("capscatter_tiles")


class TilesError(Exception):
    """A tiled scatter cannot be done as asked (bad input, not converged)."""


class TilesCancelled(TilesError):
    """The progress callback or the cancel event stopped the run."""


class TiledResult:
    """The merged samples, in tile order (the layout `capscatter sample` writes): positions,
    normals [n, 3], weights, capacities (targets t_i), masses (cells of the global diagram, as
    checked), groups, faces [n], barycentric [n, 2]; stats (a dict: plan, sweeps, errors, tasks)."""


# The check windows reach this many times as far as the sweep windows: each is evaluated on its
# own, so no gap keeps them apart, and the certificate (certificate.py) needs the cells' distance
# to the window's edge with a margin.
CHECK_REACH = 2.0
# A check that cannot be certified is evaluated again in windows grown by this much beyond the
# factor of distance the certificate lacked, at most CHECK_RETRIES times, before it is an error.
CHECK_GROWTH = 1.25
CHECK_RETRIES = 2
SEAM_BAND = 4.0  # spacings from a cut within which the first sweep relaxes samples (plan.py), at most
# The sweeps' windows solve their free cells to this fraction of the run's tolerance. Reason: the
# sweeps are an alternating (Schwarz) iteration in which each window's solve moves the masses of
# the cells it holds, so the merged cells end about as far off as the windows leave theirs: with
# windows solved to the tolerance itself the sweeps level off just below it, or just above it
# where many windows meet (bench/README.md, "Tiled scatters").
WINDOW_TOLERANCE = 0.1


def _spacing(area, mass, largest_target):
    """Neighbour distance of hexagonal cells of the largest target at the mean density."""
    return math.sqrt(2.0 * (area / mass) * largest_target / math.sqrt(3.0))


CANCEL_POLL = 0.2  # seconds between two looks at the cancel event while tasks run


class _Phase:
    """Tasks of one phase, submitted together; results in submission order. A cancel (the
    ``cancel`` event, looked up every CANCEL_POLL seconds, the progress callback, or any
    exception such as KeyboardInterrupt) sets the run's stop event, which the running tasks
    poll (tasks.py), and cancels the phase's futures."""

    def __init__(self, client, progress, cancel, stats, stop):
        self.client = client
        self.progress = progress
        self.cancel = cancel
        self.stats = stats
        self.stop = stop  # the run's dask.distributed Event

    def _finished(self, pending):
        """The futures of ``pending`` that are done, waiting up to CANCEL_POLL seconds for one;
        raises TilesCancelled once the cancel event is set."""
        from dask.distributed import wait

        if self.cancel is not None and self.cancel.is_set():
            raise TilesCancelled("cancelled")
        try:
            return wait(pending, timeout=CANCEL_POLL, return_when="FIRST_COMPLETED").done
        except TimeoutError:
            return set()

    def run(self, name, calls):
        """calls: (label, (function, *arguments)) of tasks.py functions."""
        futures = [self.client.submit(args[0], *args[1:], pure=False) for _, args in calls]
        index = {f.key: i for i, f in enumerate(futures)}
        pending = set(futures)
        done = 0
        try:
            if self.progress is not None and self.progress(name, None, 0, len(calls)):
                raise TilesCancelled("cancelled by the progress callback")
            while pending:
                for future in sorted(self._finished(pending), key=lambda f: index[f.key]):
                    pending.discard(future)
                    if future.status == "error":
                        raise TilesError("%s, %s: %s" % (name, calls[index[future.key]][0], future.exception()))
                    done += 1
                    if self.progress is not None and self.progress(name, calls[index[future.key]][0], done,
                                                                   len(calls)):
                        raise TilesCancelled("cancelled by the progress callback")
        except BaseException:
            self.stop.set()
            self.client.cancel(futures)
            raise
        results = [f.result() for f in futures]
        self.stats.setdefault("tasks", []).extend(
            dict(r["report"], phase=name, window=label) for (label, _), r in zip(calls, results))
        return results


def _window_sites(window, xy):
    """The window's sites (global ids, ascending) and their held flags."""
    ids = np.nonzero(tile_plan.in_box(xy, window.surface))[0]
    held = (~tile_plan.in_box(xy[ids], window.free)).astype(np.uint8)
    return ids, held


def _sweep(phase, name, windows, surface, state, tolerance, lloyd_rounds, threads, seed=None):
    """One sweep over `windows` (run at once), each solved to WINDOW_TOLERANCE times the run's
    `tolerance`; updates state's positions and weights. With a seed, the Lloyd rounds end with
    the randomness improvement (a stream per window)."""
    pos, w, t = state["positions"], state["weights"], state["targets"]
    xy = pos[:, :2]
    calls, sites = [], []
    for k, win in enumerate(windows):
        ids, held = _window_sites(win, xy)
        if not (held == 0).any():
            continue
        sites.append((ids, held))
        stream = 0 if seed is None else (seed * 1000003 + 7919 * (k + 1)) % 2147483648
        calls.append((win.name, (tasks.solve_window, surface, win.surface, pos[ids], w[ids], t[ids], held,
                                 WINDOW_TOLERANCE * tolerance, lloyd_rounds, threads, seed is not None, stream,
                                 phase.stop.name)))
    results = phase.run(name, calls) if calls else []
    new_pos, new_w = pos.copy(), w.copy()
    covered = np.zeros(len(pos), bool)
    for (ids, held), r in zip(sites, results):
        free = held == 0
        new_pos[ids[free]] = r["positions"][free]
        new_w[ids[free]] = r["weights"][free]
        covered[ids[free]] = True
    state["positions"], state["weights"] = new_pos, new_w
    return covered


def _check(phase, name, windows, surface, state, lattice, threads):
    """Every sample's cell mass, each from the check window of its tile (the windows' free boxes
    are a partition of the plane), and the coarse Galerkin matrix (coarse.py)."""
    pos, w = state["positions"], state["weights"]
    xy = pos[:, :2]
    calls, parts = [], []
    for win in windows:
        ids = np.nonzero(tile_plan.in_box(xy, win.surface))[0]
        own = tile_plan.in_box(xy[ids], win.free)
        if not own.any():
            continue
        parts.append((ids, own))
        calls.append((win.name, (tasks.check_cells, surface, win.surface, pos[ids], w[ids],
                                 own.astype(np.uint8), lattice, threads)))
    masses = np.full(len(pos), np.nan)
    galerkin = np.zeros((lattice.size, lattice.size))
    for (ids, own), r in zip(parts, phase.run(name, calls)):
        masses[ids[own]] = r["masses"][own]
        galerkin += r["galerkin"]
    return masses, galerkin


def _certify(phase, windows, surface, state, threads):
    """The certificate of the checked cells (certificate.py), from every check window: flags [n]
    of the samples whose cell is certified to be its cell in the diagram of all samples on the
    whole surface, and the least ratio of a distance the certificate has to the one it needs
    (above 1 when every flag is set)."""
    pos, w = state["positions"], state["weights"]
    xy = pos[:, :2]
    calls, parts = [], []
    for win in windows:
        ids = np.nonzero(tile_plan.in_box(xy, win.surface))[0]
        if not len(ids):
            raise TilesError("%s has no sample over its surface: its part of the surface is not "
                             "covered by the check (use fewer tiles)" % win.name)
        own = tile_plan.in_box(xy[ids], win.free)
        parts.append((ids, own))
        calls.append((win.name, (tasks.cell_reach, surface, win.surface, win.free, pos[ids], w[ids],
                                 own.astype(np.uint8), threads)))
    results = phase.run("certify", calls)
    return certificate.certify_windows([(win.free, win.surface) for win in windows], parts, results, xy, w)


def _certified(phase, layout, surface, state, masses, tolerance, threads):
    """The checked masses, certified (``_certify``); where the certificate fails, the check and
    its certificate are done again in check windows grown by CHECK_GROWTH beyond the factor of
    distance that was lacking (the masses must then still meet the tolerance), at most
    CHECK_RETRIES times. Returns the masses, the certificate's margin and the check windows'
    reach in halos; raises TilesError when the cells cannot be certified or a grown check finds
    a cell off the tolerance."""
    reach, windows = CHECK_REACH, layout.checks
    for attempt in range(CHECK_RETRIES + 1):
        if attempt:
            masses = _check(phase, "check (grown)", windows, surface, state, layout.lattice, threads)[0]
            error = _relative_error(masses, state["targets"])
            if error > tolerance:
                raise TilesError("a check in windows grown to %.3g halos finds max relative capacity "
                                 "error %.3g (tolerance %g): the sweeps' windows were too small for "
                                 "the cells (use a larger halo)" % (reach, error, tolerance))
        flags, least = _certify(phase, windows, surface, state, threads)
        if flags.all():
            return masses, least, reach
        reach *= CHECK_GROWTH / least
        windows = tile_plan.check_windows(layout.plan, reach * layout.halo_length)
    raise TilesError("%d cells of the merged result cannot be certified to be cells of the whole "
                     "surface's diagram in their check windows, grown %d times (the certificate "
                     "lacks a factor %.3g of distance): use a larger halo"
                     % (int((~flags).sum()), CHECK_RETRIES, 1.0 / least))


def _relative_error(masses, targets):
    return float(np.max(np.abs(masses - targets) / targets))


def _client(scheduler, workers):
    """(client, cluster or None): a client of the scheduler at `scheduler`, or of a new
    LocalCluster of `workers` single-threaded worker processes on 127.0.0.1."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address="127.0.0.1:0")
    return Client(cluster), cluster


def _stop_event(client):
    """A new dask.distributed Event on the client's scheduler: the run's stop event (tasks.py)."""
    from dask.distributed import Event

    return Event("capscatter-tiles-stop-%s" % uuid.uuid4().hex, client=client)


class _Layout:
    """What the planning gives the phases: the plan, the window grids, the check windows, the
    coarse lattice (two layers in a frame other than xy: coarse.py), the largest relative
    error of a tile's mass (plan.tile_mass_error), and the halo's length."""

    def __init__(self, plan, halo, spacing, tile_mass_error, layers):
        gap, reach = 0.55 * halo * spacing, halo * spacing
        self.tile_mass_error = tile_mass_error
        narrowest = tile_plan.narrowest_tile(plan)
        if narrowest <= 4 * gap:  # the two offsets' gaps would meet (plan.py)
            raise TilesError("the tiles are too small for the halo: the narrowest is %.3g wide, "
                             "the windows need more than %.3g (use fewer tiles or a smaller halo)"
                             % (narrowest, 4 * gap))
        # Narrower bands in tiles too small for them: tiles wider than 2 band + halo (plan.py).
        band = min(SEAM_BAND * spacing, 0.45 * (narrowest - reach))
        columns, rows = plan.shape
        self.plan = plan
        self.grids = [("corners", tile_plan.shifted_windows(plan, True, True, gap, reach)),
                      ("columns", tile_plan.shifted_windows(plan, True, False, gap, reach)),
                      ("rows", tile_plan.shifted_windows(plan, False, True, gap, reach)),
                      ("tiles", tile_plan.shifted_windows(plan, False, False, gap, reach))]
        self.seams = tile_plan.seam_bands(plan, band, gap, reach)
        self.halo_length = reach
        self.checks = tile_plan.check_windows(plan, CHECK_REACH * reach)
        self.lattice = coarse.Lattice(plan.bbox, 2 * columns, 2 * rows, layers)


def _layout(surface, counts, theta, tiles, halo, frame):
    native = tasks.binding.native()
    try:
        mesh = native.Mesh(surface.vertices, surface.triangles, surface.density)
        area, mass = mesh.measure()
        v = surface.vertices
        bbox = (float(v[:, 0].min()), float(v[:, 0].max()), float(v[:, 1].min()), float(v[:, 1].max()))
        plan = tile_plan.plan_tiles(mesh, bbox, counts, theta, tiles[0], tiles[1])
        mass_error = tile_plan.tile_mass_error(mesh, plan, theta)
    except (native.NativeError, ValueError) as ex:
        raise TilesError(str(ex)) from None
    return _Layout(plan, halo, _spacing(area, mass, float(theta.max()) * plan.unit), mass_error,
                   1 if frame.identity else 2)


def _sample_tiles(phase, layout, surface, theta, seed, tolerance, threads):
    """The tiles sampled apart, concatenated in tile order: the state of the sweeps."""
    plan = layout.plan
    calls = [("tile %d" % i, (tasks.sample_tile, surface, box, plan.counts[c, r], theta,
                              (seed * 1000003 + i) % 2147483648, tolerance, threads, phase.stop.name))
             for i, (c, r), box in plan.tiles()]
    results = phase.run("tiles", calls)
    state = {key: np.concatenate([r[key] for r in results]) for key in ("positions", "weights", "groups")}
    state["targets"] = theta[state["groups"]] * plan.unit
    return state


def _converge(phase, layout, surface, state, tolerance, seam_rounds, max_sweeps, threads, seed):
    """Coarse step and sweeps until every cell is within the tolerance; returns the checked
    masses and the largest error before the first sweep and after each."""
    masses, galerkin = _check(phase, "check", layout.checks, surface, state, layout.lattice, threads)
    errors = [_relative_error(masses, state["targets"])]
    log.info("before the sweeps: max relative capacity error %.3g (tolerance %g)", errors[-1], tolerance)
    for sweep in range(max_sweeps if errors[-1] > tolerance else 0):
        state["weights"] = state["weights"] + coarse.step(
            layout.lattice, galerkin, state["positions"], state["targets"] - masses)
        if sweep == 0 and seam_rounds > 0:  # the tiles relaxed their own samples, not across cuts
            for f, (name, windows) in enumerate(layout.seams):
                _sweep(phase, name, windows, surface, state, tolerance, seam_rounds, threads, seed=seed + f)
        covered = np.zeros(len(state["positions"]), bool)
        for name, windows in layout.grids:
            covered |= _sweep(phase, "%s %d" % (name, sweep), windows, surface, state, tolerance, 0, threads)
        if not covered.all():
            raise TilesError("%d samples lie in no window's free part: the tiles are too small for "
                             "the halo (use fewer tiles or a smaller halo)" % int((~covered).sum()))
        masses, galerkin = _check(phase, "check %d" % sweep, layout.checks, surface, state, layout.lattice,
                                  threads)
        errors.append(_relative_error(masses, state["targets"]))
        log.info("after sweep %d: max relative capacity error %.3g (tolerance %g)", sweep, errors[-1], tolerance)
        if errors[-1] <= tolerance:
            return masses, errors
    if errors[-1] <= tolerance:
        return masses, errors
    raise TilesError("the sweeps stopped at max relative capacity error %.3g (tolerance %g) after %d "
                     "sweeps (before the first and after each: %s)"
                     % (errors[-1], tolerance, max_sweeps, ", ".join("%.3g" % e for e in errors)))


def run_tiles(vertices, triangles, group_counts, group_capacity=None, density=None, tiles=(2, 2),
              seed=0, tolerance=1e-4, halo=2.0, seam_rounds=4, max_sweeps=30, threads=1,
              scheduler=None, workers=2, client=None, progress=None, cancel=None, frame="auto"):
    """A tiled scatter of ``group_counts`` [K] samples (relative capacities ``group_capacity``,
    default all 1) on the surface (vertices [n, 3], triangles [m, 3], density [n] or None) over a
    grid of ``tiles`` = (columns, rows) tiles of the (u, v) plane of ``frame`` (frame.py: "xy",
    "principal", or "auto": xy for a height field, else principal).

    halo: window halo in spacings of the largest cells; seam_rounds: Lloyd moves, in the first
    sweep, of the samples within SEAM_BAND spacings of a cut; max_sweeps: sweeps before giving
    up (TilesError); threads: the library's threads per task. Work goes to ``client``, else a client of ``scheduler`` (an
    address), else a new LocalCluster of ``workers`` processes. ``progress(phase, window, done,
    total)`` is called as a phase's tasks are submitted (window None, done 0) and as each ends;
    returning True cancels, as does setting the ``cancel`` event (a threading.Event, looked up
    every CANCEL_POLL seconds) or an exception such as KeyboardInterrupt: the running tasks stop
    within about a second (tasks.py) and TilesCancelled (or the exception) is raised."""
    counts = np.asarray(group_counts, dtype=np.int64).reshape(-1)
    theta = (np.ones(len(counts)) if group_capacity is None
             else np.asarray(group_capacity, dtype=np.float64).reshape(-1))
    tiles = (int(tiles[0]), int(tiles[1]))
    if len(theta) != len(counts) or not (counts >= 1).all() or not (theta > 0).all():
        raise TilesError("every group needs a count >= 1 and a capacity > 0")
    if min(tiles) < 1:
        raise TilesError("tiles must be at least 1 x 1")
    if not (0 < tolerance < 1) or not halo > 0 or seam_rounds < 0 or max_sweeps < 1:
        raise TilesError("tolerance must be in (0, 1), halo > 0, seam_rounds >= 0, max_sweeps >= 1")
    vertices = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    triangles = np.ascontiguousarray(triangles, dtype=np.int32).reshape(-1, 3)
    try:
        frame = tile_frame.choose_frame(frame, vertices, triangles, density)
    except ValueError as ex:
        raise TilesError(str(ex)) from None
    surface = tasks.SurfaceData(frame.to_frame(vertices), triangles, density)
    layout = _layout(surface, counts, theta, tiles, halo, frame)
    stats = {"tiles": list(tiles), "n": int(counts.sum()), "tile_counts": layout.plan.counts.tolist(),
             "frame": frame.name, "tile_mass_error": layout.tile_mass_error}
    own_client = client is None
    cluster = None
    if own_client:
        client, cluster = _client(scheduler, workers)
    started = time.perf_counter()
    try:
        stop = _stop_event(client)
        phase = _Phase(client, progress, cancel, stats, stop)
        surface_f = client.scatter(surface, broadcast=True, hash=False)
        state = _sample_tiles(phase, layout, surface_f, theta, seed, tolerance, threads)
        masses, stats["sweep_errors"] = _converge(phase, layout, surface_f, state, tolerance, seam_rounds,
                                                  max_sweeps, threads, seed)
        masses, stats["certificate_margin"], stats["check_reach"] = _certified(
            phase, layout, surface_f, state, masses, tolerance, threads)
        parts = _partition(layout.checks, state["positions"])
        located = phase.run("locate", [(w.name, (tasks.locate, surface_f, state["positions"][ids], threads))
                                       for w, ids in parts])
        result = _merge(state, masses, located, parts, frame, vertices, triangles)
        stats["seconds"] = time.perf_counter() - started
        stats["max_rel_capacity_error"] = stats["sweep_errors"][-1]
        result.stats = stats
        stop.clear()  # (a cancelled run leaves it set, for the tasks still running)
        return result
    finally:
        if own_client:
            client.close()
            if cluster is not None:
                cluster.close()


def _partition(windows, positions):
    """(window, ids) of the windows' own samples (free boxes: a partition), non-empty ones."""
    out = []
    for w in windows:
        ids = np.nonzero(tile_plan.in_box(positions[:, :2], w.free))[0]
        if len(ids):
            out.append((w, ids))
    return out


def _merge(state, masses, located, parts, frame, vertices, triangles):
    """The TiledResult of the converged state, its samples located on the surface in the frame
    and put back on the user's triangles (same faces and barycentric coordinates)."""
    n = len(state["positions"])
    r = TiledResult()
    r.positions = np.empty((n, 3))
    r.normals = np.empty((n, 3))
    r.faces = np.empty(n, np.int32)
    r.barycentric = np.empty((n, 2))
    for (_, ids), loc in zip(parts, located):
        r.positions[ids] = loc["positions"]
        r.normals[ids] = loc["normals"]
        r.faces[ids] = loc["faces"]
        r.barycentric[ids] = loc["barycentric"]
    if not frame.identity:
        a, b, c = (vertices[triangles[r.faces, k]] for k in range(3))
        u, v = r.barycentric[:, :1], r.barycentric[:, 1:]
        r.positions = (1 - u - v) * a + u * b + v * c
        r.normals = frame.vector_to_world(r.normals)
    r.weights = state["weights"]
    r.capacities = state["targets"]
    r.masses = masses
    r.groups = state["groups"].astype(np.int32)
    return r
