# SPDX-License-Identifier: GPL-2.0-or-later
"""Scatter pipeline shared by the operators, the background Python API and the CLI.

    job = prepare(...)   # main thread: validate, read the evaluated surface (no scene change)
    job.run(progress)    # any thread: the native sampler (no bpy access)
    obj = job.apply()    # main thread: create/replace the point object in one step

Every failure raises ScatterError before anything in bpy.data has changed; apply() removes what
it created if it fails half-way.
"""

import math
import time

import bpy
import numpy as np

from . import density as _density
from . import instancing
from . import native


class ScatterError(Exception):
    """Bad input or a failed scatter; the scene is unchanged."""


class ScatterCancelled(ScatterError):
    """The scatter was cancelled; the scene is unchanged."""


# ------------------------------------------------------------------------------------------
# Groups and counts
# ------------------------------------------------------------------------------------------

class GroupSpec(instancing.GroupInstancing):
    __slots__ = ("count", "share", "capacity")

    def __init__(self, name="", instance=None, count=None, share=1.0, capacity=1.0, **kw):
        super().__init__(name=name, instance=instance, **kw)
        self.count = count
        self.share = share
        self.capacity = capacity


_GROUP_KEYS = {"name", "instance", "count", "share", "capacity", "align_to_normal",
               "random_spin", "scale_min", "scale_max", "scale_to_footprint", "scale"}


def _lookup_instance(value, label):
    try:
        return _lookup_instance_checked(value, label)
    except ReferenceError:
        raise ScatterError("%s: its instance was removed from the file" % label) from None


def _lookup_instance_checked(value, label):
    if value is None:
        raise ScatterError("%s has no object or collection to instance" % label)
    if isinstance(value, str):
        found = bpy.data.objects.get(value) or bpy.data.collections.get(value)
        if found is None:
            raise ScatterError("%s: instance '%s' is neither an object nor a collection in this "
                               "file" % (label, value))
        value = found
    if isinstance(value, bpy.types.Object):
        try:
            value.name  # raises ReferenceError once the object has been removed
        except ReferenceError:
            raise ScatterError("%s: its instance object was removed" % label) from None
        return value
    if isinstance(value, bpy.types.Collection):
        try:
            objs = value.all_objects
        except ReferenceError:
            raise ScatterError("%s: its instance collection was removed" % label) from None
        if len(objs) == 0:
            raise ScatterError("%s: collection '%s' is empty" % (label, value.name))
        return value
    raise ScatterError("%s: instance must be an object, a collection or a name, not %s"
                       % (label, type(value).__name__))


def group_specs_from_dicts(groups):
    """Validate the API's list of group dicts into GroupSpec objects."""
    if groups is None:
        return [GroupSpec(name="points")]
    if isinstance(groups, dict):
        groups = [groups]
    groups = list(groups)
    if not groups:
        raise ScatterError("groups is empty: give at least one group (or groups=None)")
    specs = []
    for k, g in enumerate(groups):
        if not isinstance(g, dict):
            raise ScatterError("group %d must be a dict, not %s" % (k, type(g).__name__))
        unknown = set(g) - _GROUP_KEYS
        if unknown:
            raise ScatterError("group %d: unknown keys %s (known: %s)"
                               % (k, sorted(unknown), ", ".join(sorted(_GROUP_KEYS))))
        name = str(g.get("name") or "group %d" % k)
        label = "group %d ('%s')" % (k, name)
        inst = _lookup_instance(g.get("instance"), label)
        scale = g.get("scale")
        smin, smax = 1.0, 1.0
        if scale is not None:
            if isinstance(scale, (int, float)):
                smin = smax = float(scale)
            else:
                smin, smax = (float(x) for x in scale)
        smin = float(g.get("scale_min", smin))
        smax = float(g.get("scale_max", smax))
        count = g.get("count")
        specs.append(GroupSpec(
            name=name, instance=inst,
            count=None if count is None else _as_int(count, label + " count"),
            share=_as_float(g.get("share", 1.0), label + " share"),
            capacity=_as_float(g.get("capacity", 1.0), label + " capacity"),
            align_to_normal=bool(g.get("align_to_normal", True)),
            random_spin=_as_float(g.get("random_spin", 1.0), label + " random_spin"),
            scale_min=smin, scale_max=smax,
            scale_to_footprint=bool(g.get("scale_to_footprint", False))))
    return specs


def _as_int(v, label):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        if isinstance(v, float) and v.is_integer():
            return int(v)
        raise ScatterError("%s must be an integer, not %r" % (label, v))
    return int(v)


def _as_float(v, label):
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ScatterError("%s must be a number, not %r" % (label, v)) from None
    if not math.isfinite(f):
        raise ScatterError("%s must be finite, not %r" % (label, v))
    return f


def resolve_counts(total, specs):
    """Per-group sample counts: explicit counts, the rest of ``total`` split by share."""
    for k, s in enumerate(specs):
        if s.count is not None and s.count < 1:
            raise ScatterError("group %d ('%s') is empty: its count is %d, every group needs at "
                               "least 1 sample" % (k, s.name, s.count))
        if not s.capacity > 0.0:
            raise ScatterError("group %d ('%s'): capacity must be > 0 (got %g)"
                               % (k, s.name, s.capacity))
    free = [k for k, s in enumerate(specs) if s.count is None]
    fixed = sum(s.count for s in specs if s.count is not None)
    if total is None:
        if free:
            raise ScatterError("no total count given and group(s) %s have no count"
                               % ", ".join("'%s'" % specs[k].name for k in free))
        return [s.count for s in specs]
    total = _as_int(total, "count")
    if total < 1:
        raise ScatterError("count must be at least 1 (got %d)" % total)
    if not free:
        if fixed != total:
            raise ScatterError("counts do not add up: the groups ask for %d samples in all but "
                               "count=%d" % (fixed, total))
        return [s.count for s in specs]
    rest = total - fixed
    if rest < len(free):
        raise ScatterError("counts do not add up: count=%d leaves %d sample(s) for %d group(s) "
                           "without a count" % (total, rest, len(free)))
    shares = np.array([specs[k].share for k in free], np.float64)
    if np.any(shares < 0) or not shares.sum() > 0:
        raise ScatterError("group shares must be >= 0 and not all 0")
    counts = split_by_share(rest, shares)
    if min(counts) < 1:
        bad = free[int(np.argmin(counts))]
        raise ScatterError("group %d ('%s') is empty: its share of count=%d rounds to 0 samples"
                           % (bad, specs[bad].name, total))
    out = [s.count for s in specs]
    for k, c in zip(free, counts):
        out[k] = c
    return out


def split_by_share(total, shares):
    """Largest-remainder split of ``total`` into integers proportional to ``shares``."""
    shares = np.asarray(shares, np.float64)
    exact = total * shares / shares.sum()
    base = np.floor(exact).astype(np.int64)
    left = int(total - base.sum())
    order = np.argsort(-(exact - base), kind="stable")
    base[order[:left]] += 1
    return [int(c) for c in base]


# ------------------------------------------------------------------------------------------
# The job
# ------------------------------------------------------------------------------------------

class ScatterJob:
    """One scatter run. ``run`` is thread-safe (no bpy); ``apply`` must run on the main thread."""

    def __init__(self):
        self.source = None
        self.surface = None
        self.specs = None
        self.counts = None
        self.seed = 0
        self.tolerance = None
        self.max_rounds = None
        self.randomness = None
        self.threads = 0
        self.display = "FULL"
        self.warm = None           # dict(positions, weights, groups, ids) or None
        self.target = None         # existing result object to replace, or None
        self.collection = None
        self.result = None
        self.ids = None
        self.error = None
        self.cancelled = False
        self.cancel_requested = False
        self.phase = ""
        self.fraction = 0.0
        self.done = False
        self.timings = {}          # seconds per phase, for the benchmark

    # --- worker thread ---------------------------------------------------------------------
    def run(self, progress=None):
        """Run the sampler; sets ``result`` or ``error`` (never raises, except from progress)."""
        def cb(phase, fraction):
            self.phase = phase
            self.fraction = fraction
            if progress is not None and progress(phase, fraction):
                self.cancel_requested = True
            return self.cancel_requested
        t0 = time.perf_counter()
        try:
            if self.cancel_requested:
                raise native.NativeError(native.STATUS_CANCELLED, "cancelled")
            mesh = native.Mesh(self.surface.vertices, self.surface.triangles,
                               self.surface.density)
            try:
                w = self.warm or {}
                self.result = native.sample(
                    mesh, self.counts, [s.capacity for s in self.specs],
                    init_positions=w.get("positions"), init_weights=w.get("weights"),
                    init_groups=w.get("groups"), seed=self.seed, tolerance=self.tolerance,
                    max_rounds=self.max_rounds, randomness=self.randomness,
                    threads=self.threads, progress=cb)
            finally:
                mesh.close()
        except native.NativeError as ex:
            if ex.status == native.STATUS_CANCELLED:
                self.cancelled = True
                self.error = "cancelled"
            else:
                self.error = "sampler failed (%s): %s" % (
                    native.STATUS_NAMES.get(ex.status, ex.status), ex)
        except Exception as ex:  # report, never leave the job hanging
            self.error = "%s: %s" % (type(ex).__name__, ex)
        finally:
            self.timings["native"] = time.perf_counter() - t0
            self.done = True

    def raise_if_failed(self):
        if self.cancelled:
            raise ScatterCancelled("scatter cancelled; nothing was changed")
        if self.error:
            raise ScatterError(self.error)
        if self.result is None:
            raise ScatterError("the sampler has not run")

    # --- main thread -----------------------------------------------------------------------
    def _arrays(self):
        r = self.result
        n = len(r.positions)
        if n != sum(self.counts):
            raise ScatterError("the sampler returned %d samples, %d were asked for"
                               % (n, sum(self.counts)))
        ids = np.arange(n, dtype=np.int64)
        w = self.warm
        if w is not None and w.get("ids") is not None and len(w["ids"]) == n and \
                np.array_equal(np.asarray(w["groups"]), r.groups):
            ids = np.asarray(w["ids"], np.int64)
        # Footprint: the cell's world-space area relative to the group's mean.
        dens = _density.density_at(self.surface, r.faces, r.barycentric)
        dmax = float(self.surface.density.max()) if self.surface.density is not None else 1.0
        area = r.capacities / np.maximum(dens, 1e-3 * dmax)
        foot = np.ones(n)
        for k in range(len(self.counts)):
            sel = r.groups == k
            if np.any(sel):
                foot[sel] = np.sqrt(area[sel] / area[sel].mean())
        return ids, foot

    def apply(self):
        """Create (or replace) the point object; returns it."""
        self.raise_if_failed()
        r = self.result
        t0 = time.perf_counter()
        ids, foot = self._arrays()
        src = self.source
        created = []
        try:
            target = self.target
            base = target.name if target is not None else "%s_scatter" % src.name
            mesh = instancing.new_point_mesh(base, r.positions, r.normals, r.groups,
                                             r.capacities, r.masses, r.weights, ids, foot)
            created.append(("meshes", mesh))
            t1 = time.perf_counter()
            ng = instancing.new_node_tree("CapacityScatter %s" % base, self.specs, self.display,
                                          self.seed)
            created.append(("node_groups", ng))
            t2 = time.perf_counter()
            if target is None:
                obj = bpy.data.objects.new(base, mesh)
                created.append(("objects", obj))
                instancing.attach_modifier(obj, ng)
                self.collection.objects.link(obj)
            else:
                obj = target
                old_mesh = obj.data
                old_ng = instancing.modifier_tree(obj)
                obj.data = mesh
                obj.matrix_world = ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))
                instancing.attach_modifier(obj, ng)
                if old_mesh is not None and old_mesh.users == 0:
                    bpy.data.meshes.remove(old_mesh)
                if old_ng is not None and old_ng.users == 0:
                    bpy.data.node_groups.remove(old_ng)
                mesh.name = base
                ng.name = "CapacityScatter %s" % base
        except Exception as ex:
            for kind, idb in reversed(created):
                try:
                    getattr(bpy.data, kind).remove(idb)
                except (ReferenceError, RuntimeError):
                    pass
            if isinstance(ex, ScatterError):
                raise
            raise ScatterError("could not create the result: %s" % ex) from ex
        self.ids = ids
        t3 = time.perf_counter()
        self.timings.update(write_points=t1 - t0, node_tree=t2 - t1, link=t3 - t2)
        return obj


def warm_start_from(result_obj, counts, surface, seed):
    """Initial samples for Re-scatter from a result object, adapted to new group counts."""
    pts = instancing.read_points(result_obj)
    pos = pts["positions"]
    old_groups = pts.get("group", np.zeros(len(pos), np.int32)).astype(np.int32)
    weights = pts.get("weight")
    ids = pts.get("id")
    old_counts = [int(np.sum(old_groups == k)) for k in range(len(counts))]
    if old_counts == list(counts) and len(old_groups) == sum(counts):
        order = np.argsort(old_groups, kind="stable")
        return {"positions": pos[order], "groups": old_groups[order],
                "weights": None if weights is None else weights[order].astype(np.float64),
                "ids": None if ids is None else ids[order]}
    # Counts changed: keep up to count samples per group, fill the rest with random points.
    rng = np.random.default_rng(seed)
    masses = _density.triangle_masses(surface)
    cdf = np.cumsum(masses)
    next_id = int(ids.max()) + 1 if ids is not None and len(ids) else 0
    out_pos, out_groups, out_ids = [], [], []
    for k, c in enumerate(counts):
        sel = np.nonzero(old_groups == k)[0][:c]
        out_pos.append(pos[sel])
        out_groups.append(np.full(len(sel), k, np.int32))
        out_ids.append(ids[sel] if ids is not None else np.arange(len(sel)) + next_id)
        if ids is None:
            next_id += len(sel)
        missing = c - len(sel)
        if missing > 0:
            tri = np.searchsorted(cdf, rng.random(missing) * cdf[-1])
            tri = np.minimum(tri, len(masses) - 1)
            u, v = rng.random(missing), rng.random(missing)
            flip = u + v > 1
            u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
            t = surface.triangles[tri]
            V = surface.vertices
            p = (1 - u - v)[:, None] * V[t[:, 0]] + u[:, None] * V[t[:, 1]] + v[:, None] * V[t[:, 2]]
            out_pos.append(p)
            out_groups.append(np.full(missing, k, np.int32))
            out_ids.append(np.arange(missing) + next_id)
            next_id += missing
    return {"positions": np.concatenate(out_pos), "groups": np.concatenate(out_groups),
            "weights": None, "ids": np.concatenate(out_ids)}


def prepare(obj, *, depsgraph, counts_total, specs, density=None, density_channel="VALUE",
            density_exponent=1.0, density_invert=False, seed=0, tolerance=None, max_rounds=None,
            randomness=None, threads=0, display="FULL", target=None, warm=False,
            collection=None):
    """Validate everything and read the surface. Raises ScatterError; changes nothing."""
    if obj is None:
        raise ScatterError("no object given")
    if not isinstance(obj, bpy.types.Object):
        raise ScatterError("expected a mesh object, got %s" % type(obj).__name__)
    try:
        obj.name
    except ReferenceError:
        raise ScatterError("the object was removed") from None
    if obj.type != "MESH":
        raise ScatterError("object '%s' is a %s, not a mesh" % (obj.name, obj.type.lower()))
    src, name = "NONE", ""
    if density is not None:
        if isinstance(density, (tuple, list)) and len(density) == 2:
            src, name = str(density[0]).upper(), str(density[1])
            if src in {"COLOR_ATTRIBUTE", "VERTEX_COLOR", "COLOR"}:
                src = "COLOR"
            if src not in {"VERTEX_GROUP", "COLOR"}:
                raise ScatterError("density kind must be 'VERTEX_GROUP' or 'COLOR', not %r"
                                   % (density[0],))
        else:
            raise ScatterError("density must be None, ('VERTEX_GROUP', name) or ('COLOR', name)")
    if display not in instancing.DISPLAY_MODES:
        raise ScatterError("display must be one of %s" % ", ".join(instancing.DISPLAY_MODES))
    if tolerance is not None and not (0 < float(tolerance) < 1):
        raise ScatterError("tolerance must be in (0, 1)")
    counts = resolve_counts(counts_total, specs)
    for s in specs:
        if s.instance is not None and s.instance == obj:
            raise ScatterError("group '%s' instances the surface object itself" % s.name)
    if native.load() is None:
        raise ScatterError(native.load_error())
    t0 = time.perf_counter()
    try:
        surface = _density.read_surface(obj, depsgraph, src, name, density_channel,
                                        float(density_exponent), bool(density_invert))
    except _density.InputError as ex:
        raise ScatterError(str(ex)) from None
    t_read = time.perf_counter() - t0
    job = ScatterJob()
    job.timings["read"] = t_read
    job.source = obj
    job.surface = surface
    job.specs = specs
    job.counts = counts
    job.seed = int(seed)
    job.tolerance = tolerance
    job.max_rounds = max_rounds
    job.randomness = randomness
    job.threads = threads
    job.display = display
    job.target = target
    if warm:
        if target is None:
            raise ScatterError("nothing to re-scatter: the object has no scatter result yet")
        t0 = time.perf_counter()
        job.warm = warm_start_from(target, counts, surface, seed)
        job.timings["warm_start"] = time.perf_counter() - t0
    if collection is None:
        collection = (obj.users_collection[0] if obj.users_collection
                      else bpy.context.scene.collection)
    job.collection = collection
    return job


# ------------------------------------------------------------------------------------------
# Storing settings on the object
# ------------------------------------------------------------------------------------------

def store_settings(obj, result_obj, job, density=None, density_channel="VALUE",
                   density_exponent=1.0, density_invert=False):
    """Write the API call's settings into obj.capacity_scatter (if the add-on is registered)."""
    st = getattr(obj, "capacity_scatter", None)
    if st is None:
        return
    from .properties import suspend_refresh
    with suspend_refresh():
        _store_settings(st, obj, result_obj, job, density, density_channel, density_exponent,
                        density_invert)


def _store_settings(st, obj, result_obj, job, density, density_channel, density_exponent,
                    density_invert):
    st.count_mode = "PER_GROUP"
    st.count = int(sum(job.counts))
    if density is None:
        st.density_source = "NONE"
    else:
        kind = "VERTEX_GROUP" if str(density[0]).upper() == "VERTEX_GROUP" else "COLOR"
        st.density_source = kind
        if kind == "VERTEX_GROUP":
            st.density_vertex_group = density[1]
        else:
            st.density_color = density[1]
    st.density_channel = density_channel
    st.density_exponent = density_exponent
    st.density_invert = density_invert
    st.seed = job.seed
    if job.tolerance is not None:
        st.tolerance = job.tolerance
    if job.max_rounds is not None:
        st.max_rounds = job.max_rounds
    if job.randomness is not None:
        st.randomness = bool(job.randomness)
    st.display = job.display
    st.groups.clear()
    for s, c in zip(job.specs, job.counts):
        g = st.groups.add()
        g.name = s.name
        if isinstance(s.instance, bpy.types.Collection):
            g.instance_type = "COLLECTION"
            g.instance_collection = s.instance
        elif s.instance is not None:
            g.instance_type = "OBJECT"
            g.instance_object = s.instance
        g.count = c
        g.share = s.share
        g.capacity = s.capacity
        g.align_to_normal = s.align_to_normal
        g.random_spin = s.random_spin
        g.scale_min = s.scale_min
        g.scale_max = s.scale_max
        g.scale_to_footprint = s.scale_to_footprint
    st.result = result_obj
    rs = getattr(result_obj, "capacity_scatter", None)
    if rs is not None:
        rs.source = obj


# ------------------------------------------------------------------------------------------
# Public background API
# ------------------------------------------------------------------------------------------

def scatter(obj, count=None, density=None, groups=None, seed=0, *, density_channel="VALUE",
            density_exponent=1.0, density_invert=False, tolerance=None, max_rounds=None,
            randomness=None, threads=0, display="FULL", collection=None, progress=None,
            cancel_event=None, depsgraph=None):
    """Scatter capacity-constrained blue-noise samples on ``obj`` and instance the groups.

    obj       a mesh object; its evaluated mesh (modifiers applied) in world space is used
    count     total number of samples (may be omitted when every group gives a count)
    density   None, ('VERTEX_GROUP', name) or ('COLOR', color attribute name)
    groups    list of dict(instance=object|collection|name, count=int, capacity=float,
              share=float, align_to_normal=bool, random_spin=0..1, scale=(min, max),
              scale_to_footprint=bool, name=str); None: one group, points only
    seed      RNG seed
    progress  optional callable(phase, fraction) -> True to cancel
    cancel_event  optional threading.Event: set it (from another thread) to cancel
    Returns the new point object. Raises ScatterError (ScatterCancelled on cancel) with the
    scene unchanged.
    """
    from . import ensure_registered
    ensure_registered()
    specs = group_specs_from_dicts(groups)
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    job = prepare(obj, depsgraph=depsgraph, counts_total=count, specs=specs, density=density,
                  density_channel=density_channel, density_exponent=density_exponent,
                  density_invert=density_invert, seed=seed, tolerance=tolerance,
                  max_rounds=max_rounds, randomness=randomness, threads=threads,
                  display=display, collection=collection)
    if cancel_event is not None:
        user_progress = progress

        def progress(phase, fraction):
            stop = bool(user_progress(phase, fraction)) if user_progress is not None else False
            return stop or cancel_event.is_set()
    job.run(progress)
    result_obj = job.apply()
    try:
        store_settings(obj, result_obj, job, density, density_channel, density_exponent,
                       density_invert)
    except Exception:
        pass  # the result exists and is valid; settings are a convenience
    return result_obj
