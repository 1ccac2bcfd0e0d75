# SPDX-License-Identifier: GPL-2.0-or-later
"""Sampling elsewhere: export a surface for `capscatter sample` or the tiled runner
(`python -m capscatter_tiles`, which needs Dask, absent from Blender's Python), and import
their samples back as the object's ordinary result.

    capacity_scatter.export_surface(obj, "terrain.off")
    #   capscatter sample terrain.off -n 5000 --groups 1:3000,4:2000 -o samples.ply
    #   python -m capscatter_tiles terrain.off -n 5000 --tiles 2x2 -o samples.ply
    capacity_scatter.import_samples(obj, "samples.ply", groups=[...])

The surface is written exactly as a Scatter hands it to the sampler (density.read_surface: the
evaluated mesh, its loop triangles, every vertex in the object's frame: world axes and scale,
origin at the object's origin), so the samples' positions and capacities are those of a
Scatter in the same frame, and the tiles cut the world's xy plane (for a height field; else the
plane of the surface's principal axes, capscatter_tiles/frame.py). With a density the surface
is a PLY whose vertex property ``density`` is the per-vertex density the Scatter would sample
(for `capscatter sample MESH.ply --density density`; the tiled runner reads OFF only). The
import stores the samples in the object's local space, as a Scatter does.
"""

import bpy
import numpy as np

from . import api, native, result_info, sample_files
from . import density as _density
from .parameters import SamplerSettings, ScatterError
from .scatter_spec import check_groups, density_spec, group_capacities, group_specs_from_dicts
from .surfaces import SurfaceSet


def _read_surface(obj, depsgraph, density):
    """The SurfaceSet of obj alone, with the DensitySpec ``density`` (raises ScatterError;
    masks and an exclusion are refused: not carried over yet)."""
    api.scatter_surfaces(obj)
    d = density
    if d.masks or d.exclusion is not None:
        raise ScatterError("masks and exclusion zones are not carried to an exported surface "
                           "yet: turn them off, or scatter in Blender")
    try:
        return SurfaceSet([_density.read_surface(
            obj, depsgraph, d.source, d.name, d.channel, d.exponent, d.invert, d.feature_size,
            uv_map=d.uv_map)])
    except _density.InputError as ex:
        raise ScatterError(str(ex)) from None


def export_surface(obj, path, density=None, *, density_channel="VALUE", density_exponent=1.0,
                   density_invert=False, density_feature_size=0.0, depsgraph=None):
    """See export_density_spec: ``density`` and its options as for scatter()."""
    return export_density_spec(obj, path, density_spec(
        density, density_channel, density_exponent, density_invert, density_feature_size),
        depsgraph=depsgraph)


def export_density_spec(obj, path, dens, *, depsgraph=None):
    """Write obj's evaluated mesh (modifiers applied, loop triangles, the object's frame) to
    ``path``, atomically: ASCII OFF without a density; with one (the DensitySpec ``dens``),
    a binary PLY whose vertex property ``density`` is the per-vertex density
    a Scatter would sample (vertices split where corner values differ), for `capscatter sample
    PATH --density density` (the tiled runner reads OFF only). Returns dict(path, vertices,
    triangles, area, mass). Raises ScatterError; the scene is not changed."""
    want = ".off" if dens.source == "NONE" and dens.feature_size == 0.0 else ".ply"
    if not str(path).lower().endswith(want):
        raise ScatterError("%s: %s" % (path, "a surface with a density is written as PLY (OFF "
                                       "carries no vertex property): name a .ply file"
                                       if want == ".ply" else "the surface is written as ASCII "
                                       "OFF: name a .off file"))
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    surface = _read_surface(obj, depsgraph, dens)
    if want == ".off":
        data = sample_files.off_bytes(surface.vertices, surface.triangles)
    else:
        data = sample_files.density_ply_bytes(surface.vertices, surface.triangles,
                                              surface.density)
    try:
        written = sample_files.write_atomic(path, data)
    except OSError as ex:
        raise ScatterError("could not write %s: %s" % (path, ex)) from None
    return {"path": written, "vertices": surface.n_vertices, "triangles": surface.n_triangles,
            "area": surface.area, "mass": float(_density.triangle_masses(surface).sum())}


def _masses(surface, positions, weights):
    """Each sample's achieved cell mass: its restricted power cell, clipped exactly."""
    if native.load() is None:
        raise ScatterError(native.load_error())
    mesh = native.Mesh(surface.vertices, surface.triangles, surface.density)
    try:
        return mesh.rpd(positions, weights)[0]
    except native.NativeError as ex:
        raise ScatterError("could not measure the imported samples' cells: %s" % ex) from None
    finally:
        mesh.close()


def _result(samples, masses):
    """The file's samples as the native.Result a sampler run would give."""
    r = native.Result()
    r.positions = np.ascontiguousarray(samples["positions"])
    r.normals = np.ascontiguousarray(samples["normals"])
    r.weights = samples["weights"]
    r.capacities = samples["capacities"]
    r.masses = masses
    r.groups = samples["groups"].astype(np.int32)
    r.faces = samples["faces"].astype(np.int32)
    r.barycentric = np.ascontiguousarray(samples["barycentric"])
    r.stats = None
    return r


def import_samples(obj, path, groups=None, density=None, *, density_channel="VALUE",
                   density_exponent=1.0, density_invert=False, density_feature_size=0.0,
                   display="FULL", collection=None, seed=0, depsgraph=None):
    """Make the samples of ``path`` (a `capscatter sample` or capscatter_tiles PLY of the
    surface export_surface wrote) obj's result, as a Scatter would: one point per sample in
    obj's local space, the groups instanced, ids, display, replacing obj's previous result.

    groups    as for scatter() (None: one group, points only); the file's group k is
              groups[k], its capacities must be the groups' relative capacities and a group's
              count, when given, its number of samples in the file
    density   and its options: those the surface was exported with (the same mesh and density
              then, so the samples' faces and capacities are checked against it)
    seed      drives the instances' random spin and scale (stored as the scatter's seed)
    Returns the point object. Raises ScatterError with the scene unchanged when the file is
    not such a PLY (malformed, truncated, a non-finite value) or does not belong to obj's
    evaluated mesh as it is now (a face beyond its triangles, a (face, u, v) that does not
    give the sample's xyz, capacities not summing to its density-weighted area) or to
    ``groups``."""
    from . import ensure_registered
    ensure_registered()
    dens = density_spec(density, density_channel, density_exponent, density_invert,
                        density_feature_size)
    return import_specs(obj, path, group_specs_from_dicts(groups, api.resolve_instance),
                        density=dens, display=display, collection=collection, seed=seed,
                        depsgraph=depsgraph)


def import_specs(obj, path, specs, *, density=None, display="FULL", collection=None, seed=0,
                 depsgraph=None):
    """import_samples with the groups as GroupSpecs (their instances resolved), the density
    as a DensitySpec (None: uniform): the panel's settings, say."""
    if density is None:
        density = density_spec(None)
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    check_groups(specs)
    settings = SamplerSettings(seed=seed)
    surface = _read_surface(obj, depsgraph, density)
    targets, stale, collections = api.result_places(obj, [obj], specs, depsgraph, display,
                                                    collection)
    try:
        samples = sample_files.read_sample_ply(path)
        sample_files.check_on_surface(samples, surface.vertices, surface.triangles,
                                      float(_density.triangle_masses(surface).sum()))
        counts = sample_files.check_groups(samples, group_capacities(specs),
                                           [s.count for s in specs])
    except sample_files.SampleFileError as ex:
        raise ScatterError("%s; nothing was changed" % ex) from None
    for s, c in zip(specs, counts):
        s.count = c
    job = api.ScatterJob(source=obj, surfaces=[obj], surface=surface, specs=specs,
                         counts=counts, capacities=group_capacities(specs), settings=settings,
                         density=density, display=display,
                         collections=collections, targets=targets, stale=stale)
    job.result = _result(samples, _masses(surface, samples["positions"], samples["weights"]))
    job.done = True
    job.claim()
    try:
        result_obj = job.apply()
        api.store_settings(obj, job)
        result_info.mark_current(obj)
    finally:
        job.release()
    return result_obj
