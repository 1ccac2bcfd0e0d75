# SPDX-License-Identifier: GPL-2.0-or-later
"""Scatter pipeline shared by the operators, the background Python API and the CLI.

    job = prepare(...)   # main thread: validate, read the evaluated surface (no scene change)
    job.run(progress)    # any thread: the native sampler (no bpy access)
    obj = job.apply()    # main thread: create/replace the point object in one step

Every failure raises ScatterError before anything in bpy.data has changed; apply() removes what
it created if it fails half-way.
"""

import time

import bpy
import numpy as np

from . import density as _density
from . import features as _features
from . import footprint, instancing, mask_api, native, ownership, result_info
from .surfaces import SurfaceSet, merge_warm_starts, split_by_part
from .parameters import (SamplerSettings, ScatterCancelled, ScatterError,  # noqa: F401
                         ViewportSettings)
from .viewport import display_ranks
from .scatter_spec import (GroupSpec, adapt_warm_start, density_spec, footprints,  # noqa: F401
                           group_capacities, group_specs_from_dicts, resolve_counts,
                           sample_ids)


# ------------------------------------------------------------------------------------------
# Instances
# ------------------------------------------------------------------------------------------

def resolve_instance(value, label):
    """The object or collection a group instances, from an ID or a name (raises ScatterError
    when it is missing, removed or an empty collection)."""
    try:
        return _resolve_instance(value, label)
    except ReferenceError:
        raise ScatterError("%s: its instance was removed from the file" % label) from None


def _resolve_instance(value, label):
    if value is None:
        raise ScatterError("%s has no object or collection to instance" % label)
    if isinstance(value, str):
        value = mask_api.object_or_collection(value, label + ": instance")
    if isinstance(value, bpy.types.Object):
        value.name  # raises ReferenceError once the object has been removed
        return value
    if isinstance(value, bpy.types.Collection):
        if len(value.all_objects) == 0:
            raise ScatterError("%s: collection '%s' is empty" % (label, value.name))
        return value
    raise ScatterError("%s: instance must be an object, a collection or a name, not %s"
                       % (label, type(value).__name__))


# ------------------------------------------------------------------------------------------
# The job
# ------------------------------------------------------------------------------------------

# Sources with a run under way (their as_pointer()): one job per source at a time.
_busy_sources = set()


class ScatterJob:
    """One scatter run, made by ``prepare``. ``run`` is thread-safe (no bpy); ``apply`` must run
    on the main thread.

    Inputs (fixed at construction): source (the owner: the surface object holding the
    settings), surfaces (every surface object of the scatter, the owner first), surface
    (surfaces.SurfaceSet of their evaluated meshes), specs (GroupSpec list), counts (per
    group), settings (SamplerSettings), density (DensitySpec the surfaces were read with),
    features (features.FeatureSpec the surfaces' feature curves were found by, or None),
    display, viewport (ViewportSettings), collections (per surface, where its new result is
    linked), targets (per surface, the result object to replace, or None), stale (results of
    surfaces the scatter no longer has: removed on apply), warm (dict(positions, weights,
    groups, ids, and optionally faces and barycentric: the samples' triangles and (u, v)) to
    start from, or None).
    State: phase/fraction (progress), cancel_requested (set by any thread), done, then result
    or error/cancelled; timings (seconds per phase, for the benchmark).
    A caller that runs the job holds the source with ``claim`` until ``release``, so a second
    job on the same source is refused while the first runs."""

    def __init__(self, *, source, surfaces, surface, specs, counts, capacities, settings,
                 density, display, collections, targets, viewport=None, stale=(), warm=None,
                 timings=None, features=None):
        self.source = source
        self.source_name = source.name
        self.surfaces = list(surfaces)
        self.surface_names = [o.name for o in self.surfaces]
        self.surface = surface
        self.specs = specs
        self.counts = counts
        self.capacities = capacities
        self.settings = settings
        self.density = density
        self.features = features
        self.display = display
        self.viewport = viewport if viewport is not None else ViewportSettings()
        self.collections = list(collections)
        self.targets = list(targets)
        self.stale = list(stale)
        self.warm = warm
        self.timings = dict(timings or {})
        self.result = None
        self.ids = None
        self.error = None
        self.cancelled = False
        self.cancel_requested = False
        self.phase = ""
        self.fraction = 0.0
        self.done = False
        self._claim = None

    @property
    def target(self):
        """The owner's own result being replaced, or None."""
        return self.targets[0]

    def claim(self):
        """Hold the source for this job; raises ScatterError when another job holds it."""
        key = self.source.as_pointer()
        if key in _busy_sources:
            raise ScatterError(_busy_message(self.source_name))
        _busy_sources.add(key)
        self._claim = key

    def release(self):
        if self._claim is not None:
            _busy_sources.discard(self._claim)
            self._claim = None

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
        o = self.settings
        try:
            if self.cancel_requested:
                raise native.NativeError(native.STATUS_CANCELLED, "cancelled")
            mesh = native.Mesh(self.surface.vertices, self.surface.triangles,
                               self.surface.density)
            try:
                w = self.warm or {}
                self.result = native.sample(
                    mesh, self.counts, self.capacities,
                    init_positions=w.get("positions"), init_weights=w.get("weights"),
                    init_groups=w.get("groups"), init_faces=w.get("faces"),
                    init_barycentric=w.get("barycentric"), seed=o.seed, tolerance=o.tolerance,
                    max_rounds=o.max_rounds, randomness=o.randomness, threads=o.threads,
                    progress=cb, feature_edges=self.surface.feature_edges)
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
        s = self.surface
        dmax = float(s.density.max()) if s.density is not None else 1.0
        foot = footprints(r.capacities, _density.density_at(s, r.faces, r.barycentric),
                          r.groups, len(self.counts), dmax)
        return sample_ids(self.warm, r.groups), foot

    def _check_instances(self, obj, groups):
        """The evaluated result ``obj`` (holding samples of ``groups``) shows at least one
        instance per sample of each group that instances something (more when an instanced
        collection nests collection instances), else ScatterError: a result is never reported
        that Blender does not show (a dependency cycle, say, leaves it without instances). The
        Points display shows none in the viewport and is not checked."""
        shown_groups = [k for k, s in enumerate(self.specs) if s.instance is not None]
        expected = int(np.isin(groups, shown_groups).sum())
        if self.display == "POINTS" or expected == 0:
            return
        shown = instancing.count_instances(obj, bpy.context.evaluated_depsgraph_get())
        if shown < expected:
            raise ScatterError(
                "the result would show %d instances for %d samples (does an instance depend on "
                "the result, e.g. through a modifier?); nothing was changed" % (shown, expected))

    def check_source(self):
        """Raises ScatterError when the source or another of its surfaces was deleted after
        ``prepare``."""
        for obj, name in zip(self.surfaces, self.surface_names):
            try:
                obj.name
            except ReferenceError:
                raise ScatterError("'%s' was deleted while it was being scattered; nothing was "
                                   "changed" % name) from None

    def _check_still_there(self):
        """Objects may be deleted while the sampler runs (the modal Scatter keeps the UI live):
        a deleted surface or instance is an error; a deleted result is made again."""
        self.check_source()
        for k, s in enumerate(self.specs):
            if s.instance is not None:
                resolve_instance(s.instance, "group %d ('%s')" % (k, s.name))
        for k, src in enumerate(self.surfaces):
            try:
                if self.targets[k] is not None:
                    self.targets[k].name
            except ReferenceError:
                self.targets[k] = None
            try:
                self.collections[k].name
            except ReferenceError:
                self.collections[k] = instancing.visible_collection(src,
                                                                    bpy.context.view_layer)
        self.stale = [r for r in self.stale if _exists(r)]

    def _result_name(self, k):
        if self.targets[k] is not None:
            return self.targets[k].name
        if k == 0:
            return "%s_scatter" % self.source.name
        return "%s_scatter_%s" % (self.source.name, self.surfaces[k].name)

    def _apply_part(self, k, sel, ids, foot, ranks, created, replaced):
        """Create (or replace) the result of surface k holding the samples ``sel``."""
        r = self.result
        surf = self.surface
        base = self._result_name(k)
        t0 = time.perf_counter()
        mesh = instancing.new_point_mesh(
            base, surf.local_points(r.positions[sel], k), surf.local_normals(r.normals[sel], k),
            r.groups[sel], r.capacities[sel], r.masses[sel], r.weights[sel], ids[sel],
            foot[sel], ranks[sel])
        created.append(("meshes", mesh))
        t1 = time.perf_counter()
        ng = instancing.new_node_tree("CapacityScatter %s" % base, self.specs, self.display,
                                      self.settings.seed, surf.parts[k].matrix)
        created.append(("node_groups", ng))
        t2 = time.perf_counter()
        src, target = self.surfaces[k], self.targets[k]
        if target is None:
            obj = bpy.data.objects.new(base, mesh)
            created.append(("objects", obj))
            instancing.attach_modifier(obj, ng)
            instancing.attach_to_source(obj, src)
            self.collections[k].objects.link(obj)
        else:
            obj = target
            replaced.append(instancing.ResultState(obj))
            obj.data = mesh
            instancing.attach_to_source(obj, src)
            instancing.attach_modifier(obj, ng)
        t3 = time.perf_counter()
        for key, dt in (("write_points", t1 - t0), ("node_tree", t2 - t1), ("link", t3 - t2)):
            self.timings[key] = self.timings.get(key, 0.0) + dt
        return obj, base

    def apply(self):
        """Create (or replace) the point object of every surface; returns the owner's."""
        self.raise_if_failed()
        self._check_still_there()
        r = self.result
        t0 = time.perf_counter()
        ids, foot = self._arrays()
        ranks = display_ranks(ids, r.groups, self.settings.seed)   # over all the surfaces
        selections = split_by_part(self.surface, r.faces)
        created, replaced, made = [], [], []
        self.timings.update(write_points=time.perf_counter() - t0, node_tree=0.0, link=0.0)
        try:
            for k, sel in enumerate(selections):
                made.append(self._apply_part(k, sel, ids, foot, ranks, created, replaced))
            t3 = time.perf_counter()
            for (obj, _), sel in zip(made, selections):
                self._check_instances(obj, r.groups[sel])
            t4 = time.perf_counter()
            if self.viewport.filters:   # checked unfiltered: every sample shows an instance
                for k, (obj, _) in enumerate(made):
                    instancing.build_node_tree(
                        instancing.modifier_tree(obj), self.specs, self.display,
                        self.settings.seed, self.surface.parts[k].matrix, self.viewport,
                        bpy.context.scene)
            for state in replaced:
                state.free()
            for obj, base in made:
                obj.data.name = base
                instancing.modifier_tree(obj).name = "CapacityScatter %s" % base
        except Exception as ex:
            for state in reversed(replaced):
                state.restore()
            for kind, idb in reversed(created):
                try:
                    getattr(bpy.data, kind).remove(idb)
                except (ReferenceError, RuntimeError):
                    pass
            if isinstance(ex, ScatterError):
                raise
            raise ScatterError("could not create the result: %s" % ex) from ex
        for res in self.stale:
            remove_result(res)
        self.stale = []
        self.ids = ids
        self.results = [obj for obj, _ in made]
        self.timings["check_instances"] = t4 - t3
        return self.results[0]


def _exists(idb):
    try:
        idb.name
    except ReferenceError:
        return False
    return True


def remove_result(res):
    """Delete a result object with its point mesh and node tree (when nothing else uses
    them)."""
    ng = instancing.modifier_tree(res)
    mesh = res.data
    bpy.data.objects.remove(res)
    if mesh is not None and mesh.users == 0:
        bpy.data.meshes.remove(mesh)
    if ng is not None and ng.users == 0:
        bpy.data.node_groups.remove(ng)


def warm_start_from(results, counts, surface, seed):
    """Initial samples for Re-scatter from the surfaces' result objects (None: a surface
    without a result yet), adapted to new group counts."""
    stored = [None if r is None else instancing.read_points(r) for r in results]
    pts = merge_warm_starts(surface, stored)
    return adapt_warm_start(pts, counts, surface.vertices, surface.triangles,
                            _density.triangle_masses(surface), seed)


def _busy_message(name):
    return ("'%s' is being scattered already: wait for that run to finish, or cancel it (Esc)"
            % name)


def _check_surface_object(obj, label="object"):
    if obj is None:
        raise ScatterError("no %s given" % label)
    if not isinstance(obj, bpy.types.Object):
        raise ScatterError("expected a mesh object, got %s" % type(obj).__name__)
    try:
        obj.name
    except ReferenceError:
        raise ScatterError("the %s was removed" % label) from None
    if obj.type != "MESH":
        raise ScatterError("object '%s' is a %s, not a mesh" % (obj.name, obj.type.lower()))


def scatter_surfaces(owner, objects=(), collection=None):
    """ownership.surface_objects, checked: every named object a mesh and not a result, the
    collection a collection. Raises ScatterError."""
    _check_surface_object(owner)
    if owner.as_pointer() in _busy_sources:
        raise ScatterError(_busy_message(owner.name))
    for obj in objects:
        _check_surface_object(obj, "surface")
        if ownership.is_result(obj):
            raise ScatterError("'%s' is a scatter result, not a surface" % obj.name)
    if collection is not None and not isinstance(collection, bpy.types.Collection):
        raise ScatterError("surfaces must be mesh objects or a collection, not %s"
                           % type(collection).__name__)
    return ownership.surface_objects(owner, objects, collection)


def _result_collection(obj, depsgraph, collection):
    """Where a new result of surface ``obj`` goes: ``collection`` (it must be in the scene,
    else the result would not show), by default the first of obj's collections the view layer
    shows."""
    if collection is None:
        return instancing.visible_collection(obj, depsgraph.view_layer)
    if not isinstance(collection, bpy.types.Collection):
        raise ScatterError("collection must be a bpy.types.Collection, not %s"
                           % type(collection).__name__)
    if not instancing.in_scene(collection, depsgraph.scene):
        raise ScatterError("collection '%s' is not in the scene '%s': the result would not show"
                           % (collection.name, depsgraph.scene.name))
    return collection


def _in_scene(res, scene):
    return res is not None and scene.objects.get(res.name) == res


def current_result(obj, scene):
    """obj's own result object (ownership.owned_result) when it is in ``scene``; else None (a
    new result is made)."""
    try:
        res = ownership.owned_result(obj)
    except ReferenceError:
        return None   # a removed object: prepare says what is wrong
    return res if _in_scene(res, scene) else None


def current_results(owner, surfaces, scene):
    """The result to replace for each of ``surfaces`` (None: a new one), and the owner's
    results on surfaces no longer in the list (to remove)."""
    parts = {}
    for surf, res in ownership.owned_parts(owner):
        if _in_scene(res, scene) and surf is not None:
            parts[surf.as_pointer()] = res
    targets = [current_result(owner, scene)]
    targets += [parts.pop(s.as_pointer(), None) for s in surfaces[1:]]
    stale = [r for r in parts.values()] + [
        r for s, r in ownership.owned_parts(owner) if s is None and _exists(r)]
    return targets, stale


def _read_surfaces(surfaces, depsgraph, density, count, features=None):
    """The SurfaceSet of ``surfaces`` (``count``: the samples of the scatter, for an
    exclusion's automatic tolerance) with the feature curves ``features`` (FeatureSpec or
    None) asks for. The adaptive density is relative to the smallest feature of its surface,
    so it is refused with several surfaces (their densities would not compare). Feature curves
    are found on each surface and kept as they are (where two surfaces touch, each one's
    boundary is its own); asking for them and finding none is an error."""
    if len(surfaces) > 1 and density.feature_size > 0.0:
        raise ScatterError("the adaptive density (feature size) works on one surface, not %d: "
                           "set it to 0 or scatter the surfaces one by one" % len(surfaces))
    try:
        parts = [_density.read_surface(o, depsgraph, density.source, density.name,
                                       density.channel, density.exponent, density.invert,
                                       density.feature_size, uv_map=density.uv_map,
                                       mask_specs=density.masks, exclusion=density.exclusion,
                                       count=count, features=features)
                 for o in surfaces]
    except _density.InputError as ex:
        raise ScatterError(str(ex)) from None
    surface = SurfaceSet(parts)
    if features is not None and len(surface.feature_edges) == 0:
        raise ScatterError("Keep on Features: no edge of %s is %s" % (
            ", ".join("'%s'" % o.name for o in surfaces), features.words()))
    return surface


def result_places(obj, surfaces, specs, depsgraph, display, collection, viewport=None):
    """Checks the display, the viewport settings (ViewportSettings or None) and the groups'
    instances against the results to be made, filling the groups' footprints; returns
    (targets, stale, collections) as current_results and _result_collection give them. Raises
    ScatterError; changes nothing."""
    if display not in instancing.DISPLAY_MODES:
        raise ScatterError("display must be one of %s" % ", ".join(instancing.DISPLAY_MODES))
    if viewport is not None and viewport.culling != "NONE" and depsgraph.scene.camera is None:
        raise ScatterError("camera culling needs a scene camera, and scene '%s' has none"
                           % depsgraph.scene.name)
    try:
        footprint.fill_footprints(specs, depsgraph)
    except footprint.FootprintError as ex:
        raise ScatterError(str(ex)) from None
    targets, stale = current_results(obj, surfaces, depsgraph.scene)
    collections = [_result_collection(o, depsgraph, collection) for o in surfaces]
    for k, s in enumerate(specs):
        for surf, dest, target in zip(surfaces, collections, targets):
            problem = s.instance is not None and instancing.instance_problem(
                s.instance, surf, dest, target)
            if problem:
                raise ScatterError("group %d ('%s'): %s" % (k, s.name, problem))
    return targets, stale, collections


def prepare(obj, *, depsgraph, counts_total, specs, settings, density, display="FULL",
            viewport=None, warm=False, collection=None, surfaces=(), surface_collection=None,
            features=None):
    """Validate everything and read the surfaces (``obj``, the other ``surfaces`` and the mesh
    objects of ``surface_collection``: scatter_surfaces) into a ScatterJob. ``settings`` is a
    SamplerSettings, ``density`` a DensitySpec, ``viewport`` a ViewportSettings (None: show
    everything), ``features`` a features.FeatureSpec (samples kept on those feature curves) or
    None. Raises ScatterError; changes nothing."""
    surfaces = scatter_surfaces(obj, surfaces, surface_collection)
    targets, stale, collections = result_places(obj, surfaces, specs, depsgraph, display,
                                                collection, viewport)
    if warm and all(t is None for t in targets):
        raise ScatterError("nothing to re-scatter: the object has no scatter result yet")
    if native.load() is None:
        raise ScatterError(native.load_error())
    # Counts from the evaluated meshes' area first (checks them; an exclusion's tolerance
    # follows the count), then from the area of the surfaces as read.
    estimate = resolve_counts(counts_total, specs, footprint.surfaces_area(surfaces, depsgraph))
    timings = {}
    t0 = time.perf_counter()
    surface = _read_surfaces(surfaces, depsgraph, density, sum(estimate), features)
    timings["read"] = time.perf_counter() - t0
    counts = resolve_counts(counts_total, specs, surface.area)
    capacities = group_capacities(specs)
    warm_start = None
    if warm:
        t0 = time.perf_counter()
        warm_start = warm_start_from(targets, counts, surface, settings.seed)
        timings["warm_start"] = time.perf_counter() - t0
    return ScatterJob(source=obj, surfaces=surfaces, surface=surface, specs=specs,
                      counts=counts, capacities=capacities, settings=settings,
                      density=density, display=display, viewport=viewport,
                      collections=collections, targets=targets, stale=stale, warm=warm_start,
                      timings=timings, features=features)


# ------------------------------------------------------------------------------------------
# Storing settings on the object
# ------------------------------------------------------------------------------------------

def store_settings(obj, job, surface_objects=(), surface_collection=None):
    """Write the job's settings into obj.capacity_scatter (if the add-on is registered), with
    the other surfaces as they were named (objects, a collection), so the panel's Scatter and
    Re-scatter repeat it."""
    st = getattr(obj, "capacity_scatter", None)
    if st is None:
        return
    from .properties import suspend_refresh
    with suspend_refresh():
        _store_settings(st, obj, job)
        st.surface_collection = surface_collection
        st.surfaces.clear()
        for o in surface_objects:
            if o != obj:
                st.surfaces.add().object = o


def _store_settings(st, obj, job):
    # groups=None (points only) is stored as no group at all, which the panel reads the same way.
    points_only = len(job.specs) == 1 and job.specs[0].instance is None
    by_coverage = all(s.coverage is not None for s in job.specs)
    st.count_mode = ("TOTAL" if points_only else "COVERAGE" if by_coverage else "PER_GROUP")
    st.count = int(sum(job.counts))
    d = job.density
    st.density_source = d.source
    if d.source == "VERTEX_GROUP":
        st.density_vertex_group = d.name
    elif d.source == "COLOR":
        st.density_color = d.name
    elif d.source == "ATTRIBUTE":
        st.density_attribute = d.name
    elif d.source == "IMAGE":
        st.density_image = bpy.data.images.get(d.name) if isinstance(d.name, str) else d.name
        st.density_uv_map = d.uv_map
    mask_api.store_masks(st.masks, d.masks, d.exclusion)
    st.density_channel = d.channel
    st.density_exponent = d.exponent
    st.density_feature_size = d.feature_size
    st.density_invert = d.invert
    store_features(st, job.features)
    o = job.settings
    st.seed = o.seed
    st.tolerance = o.tolerance
    st.max_rounds_auto = o.max_rounds is None
    if o.max_rounds is not None:
        st.max_rounds = o.max_rounds
    st.randomness = o.randomness
    st.display = job.display
    st.display_percentage = job.viewport.percentage
    st.camera_culling = job.viewport.culling
    st.camera_margin = job.viewport.margin
    st.groups.clear()
    for s, c in ([] if points_only else zip(job.specs, job.counts)):
        g = st.groups.add()
        g.name = s.name
        if isinstance(s.instance, bpy.types.Collection):
            g.instance_type = "COLLECTION"
            g.instance_collection = s.instance
        elif s.instance is not None:
            g.instance_type = "OBJECT"
            g.instance_object = s.instance
        g.count = c
        if s.coverage is not None:
            g.coverage = s.coverage
        g.share = s.share
        g.capacity = s.capacity
        g.capacity_from_footprint = s.capacity_from_footprint
        g.align_to_normal = s.align_to_normal
        g.random_spin = s.random_spin
        g.scale_min = s.scale_min
        g.scale_max = s.scale_max
        g.scale_to_footprint = s.scale_to_footprint
    link_results(job)


def store_features(st, spec):
    """Write a features.FeatureSpec (None: off) into the panel's Sharp Features settings."""
    st.use_features = spec is not None
    if spec is None:
        return
    st.feature_sharp = spec.sharp
    st.feature_by_angle = spec.angle is not None
    if spec.angle is not None:
        st.feature_angle = spec.angle
    st.feature_boundary = spec.boundary


def link_results(job):
    """Make the job's results its owner's own: the owner's result, and one per other
    surface."""
    ownership.link(job.source, job.results[0])
    ownership.link_parts(job.source, list(zip(job.surfaces[1:], job.results[1:])))


# ------------------------------------------------------------------------------------------
# Public background API
# ------------------------------------------------------------------------------------------

def scatter(obj, count=None, density=None, groups=None, seed=0, *, density_channel="VALUE",
            density_exponent=1.0, density_invert=False, density_feature_size=0.0,
            masks=None, exclude=None, exclude_distance=None, exclude_tolerance=None,
            feature_sharp=False, feature_angle=None, feature_boundary=False,
            tolerance=None, max_rounds=None,
            randomness=None, threads=0, display="FULL", display_percentage=100.0,
            camera_culling="NONE", camera_margin=None, collection=None, progress=None,
            cancel_event=None, depsgraph=None, surfaces=None):
    """Scatter capacity-constrained blue-noise samples on ``obj`` and instance the groups.

    obj       a mesh object; its evaluated mesh (modifiers applied) in world space is used
    count     total number of samples (may be omitted when every group gives a count)
    density   None, ('VERTEX_GROUP', name), ('COLOR', color attribute name), ('ATTRIBUTE',
              name of a float or color attribute on points, corners or faces) or ('IMAGE',
              image or its name[, UV map name])
    density_feature_size  strength of the adaptive density from the local feature size that
              multiplies the density (parameters.DENSITY_FEATURE_SIZE; 0 = off)
    masks     list of dict(kind='SLOPE'|'ALTITUDE', min=, max=, falloff=) or
              dict(kind='PROXIMITY', objects=, mode='AVOID'|'ATTRACT', distance=, falloff=)
              (masks.py); they multiply the density
    exclude   objects, a collection or names: no sample within ``exclude_distance`` of their
              evaluated meshes (exact; ``exclude_tolerance``: masks.EXCLUSION_TOLERANCE)
    feature_sharp, feature_angle, feature_boundary  keep samples on feature curves: the edges
              marked Sharp, those whose faces' normals differ by more than feature_angle degrees
              (features.FEATURE_ANGLE; None: not by angle), the open boundary; every corner of
              a curve holds a sample (features.py). All off: no feature curves
    groups    list of dict(instance=object|collection|name, count=int, capacity=float,
              share=float, align_to_normal=bool, random_spin=0..1, scale=(min, max),
              scale_to_footprint=bool, name=str); None: one group, points only
    seed, tolerance, max_rounds, threads: see parameters.py (None: the default)
    display   FULL, BOUNDS (bounding boxes in the viewport) or POINTS (points in the viewport)
    display_percentage, camera_culling, camera_margin: what the viewport (and, with culling
              ALWAYS, renders) shows, see parameters.py and viewport.py
    progress  optional callable(phase, fraction) -> True to cancel
    cancel_event  optional threading.Event: set it (from another thread) to cancel
    surfaces  other mesh objects scattered with obj as one surface: a list of objects, a
              collection (its mesh objects, children's too), or a list of both; each gets
              its own result, a child of it, owned by obj's scatter (results(obj) lists them)
    Returns the point object: obj's result, replaced (a new one the first time). Raises
    ScatterError (ScatterCancelled on cancel) with the scene unchanged.
    """
    from . import ensure_registered
    ensure_registered()
    specs = group_specs_from_dicts(groups, resolve_instance)
    settings = SamplerSettings(seed=seed, tolerance=tolerance, max_rounds=max_rounds,
                               randomness=randomness, threads=threads)
    mask_list, exclusion = mask_api.specs_from_arguments(masks, exclude, exclude_distance,
                                                        exclude_tolerance)
    dens = density_spec(density, density_channel, density_exponent, density_invert,
                        density_feature_size, mask_list, exclusion)
    view = ViewportSettings(display_percentage, camera_culling, camera_margin)
    features = _features.feature_spec(feature_sharp, feature_angle, feature_boundary)
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    objects, surface_collection = _surface_arguments(surfaces)
    job = prepare(obj, depsgraph=depsgraph, counts_total=count, specs=specs,
                  settings=settings, density=dens, display=display, viewport=view,
                  collection=collection, surfaces=objects,
                  surface_collection=surface_collection, features=features)
    if cancel_event is not None:
        user_progress = progress

        def progress(phase, fraction):
            stop = bool(user_progress(phase, fraction)) if user_progress is not None else False
            return stop or cancel_event.is_set()
    job.claim()
    try:
        job.run(progress)
        result_obj = job.apply()
        store_settings(obj, job, objects, surface_collection)
        result_info.mark_current(obj)
    finally:
        job.release()
    return result_obj


def _surface_arguments(surfaces):
    """The API's ``surfaces`` as (objects, collection or None)."""
    if surfaces is None:
        return [], None
    if isinstance(surfaces, (bpy.types.Object, bpy.types.Collection)):
        surfaces = [surfaces]
    objects, collections = [], []
    for s in surfaces:
        (collections if isinstance(s, bpy.types.Collection) else objects).append(s)
    if len(collections) > 1:
        raise ScatterError("surfaces may name one collection, not %d" % len(collections))
    return objects, collections[0] if collections else None


def results(obj):
    """Every result object of obj's scatter: its own first, then one per other surface."""
    return ownership.owned_results(obj)
