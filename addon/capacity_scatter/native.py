# SPDX-License-Identifier: GPL-2.0-or-later
"""ctypes binding of libcapscatter (the C ABI in native/include/capscatter.h).

The library is looked up in the add-on's own ``lib/`` folder (the build copies it there); the
environment variable ``CAPSCATTER_LIBRARY`` may name another file. Nothing in this module
touches ``bpy``: ``sample()`` is safe to call from a worker thread (ctypes releases the GIL for
the duration of the native call and re-takes it for the progress callback).
"""

import ctypes
import json
import os
import sys

import numpy as np

ABI_VERSION = 1

STATUS_NAMES = {
    0: "ok",
    1: "invalid argument",
    2: "invalid mesh",
    3: "zero mass",
    4: "cancelled",
    5: "not converged",
    6: "out of memory",
    7: "internal error",
}
STATUS_CANCELLED = 4


class NativeError(Exception):
    """A libcapscatter call failed; ``status`` is the capscatter_status code."""

    def __init__(self, status, message):
        super().__init__(message)
        self.status = status


PROGRESS_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_double)


class RpdOptions(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_uint32), ("threads", ctypes.c_int32)]


class SamplerOptions(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("threads", ctypes.c_int32),
        ("seed", ctypes.c_uint64),
        ("tolerance", ctypes.c_double),
        ("max_rounds", ctypes.c_int32),
        ("max_newton_iterations", ctypes.c_int32),
        ("lloyd_init_steps", ctypes.c_int32),
        ("randomness", ctypes.c_int32),
        ("warm_start_weights", ctypes.c_int32),
        ("progress", PROGRESS_FN),
        ("progress_user_data", ctypes.c_void_p),
    ]


class MaskOptions(ctypes.Structure):
    """capscatter_mask (native/include/capscatter.h)."""
    _fields_ = [("struct_size", ctypes.c_uint32), ("kind", ctypes.c_int32),
                ("low", ctypes.c_double), ("high", ctypes.c_double),
                ("falloff", ctypes.c_double), ("z_offset", ctypes.c_double)]


# capscatter_mask kinds
MASK_SLOPE, MASK_ALTITUDE, MASK_AVOID, MASK_ATTRACT = 0, 1, 2, 3


class WindowOptions(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("threads", ctypes.c_int32),
        ("tolerance", ctypes.c_double),
        ("lloyd_rounds", ctypes.c_int32),
        ("max_newton_iterations", ctypes.c_int32),
        ("progress", PROGRESS_FN),
        ("progress_user_data", ctypes.c_void_p),
        ("randomness", ctypes.c_int32),
        ("seed", ctypes.c_uint64),
    ]


_dp = ctypes.POINTER(ctypes.c_double)
_ip = ctypes.POINTER(ctypes.c_int32)
_vp = ctypes.c_void_p

_lib = None
_load_error = None


def library_path():
    env = os.environ.get("CAPSCATTER_LIBRARY")
    if env:
        return env
    name = {"win32": "capscatter.dll", "darwin": "libcapscatter.dylib"}.get(sys.platform,
                                                                          "libcapscatter.so")
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib", name)


def _declare(lib):
    lib.capscatter_version.restype = ctypes.c_char_p
    lib.capscatter_version.argtypes = []
    lib.capscatter_last_error.restype = ctypes.c_char_p
    lib.capscatter_last_error.argtypes = []
    lib.capscatter_mesh_create.restype = ctypes.c_int
    lib.capscatter_mesh_create.argtypes = [_dp, ctypes.c_int32, _ip, ctypes.c_int32, _dp,
                                           ctypes.POINTER(_vp)]
    lib.capscatter_mesh_free.restype = None
    lib.capscatter_mesh_free.argtypes = [_vp]
    lib.capscatter_mesh_measure.restype = ctypes.c_int
    lib.capscatter_mesh_measure.argtypes = [_vp, _dp, _dp]
    lib.capscatter_density_lfs.restype = ctypes.c_int
    lib.capscatter_density_lfs.argtypes = [_vp, ctypes.c_double, _dp, _dp]
    lib.capscatter_zone_create.restype = ctypes.c_int
    lib.capscatter_zone_create.argtypes = [_dp, ctypes.c_int32, _ip, ctypes.c_int32, _ip,
                                           ctypes.c_int32, ctypes.POINTER(_vp)]
    lib.capscatter_zone_free.restype = None
    lib.capscatter_zone_free.argtypes = [_vp]
    lib.capscatter_zone_distance.restype = ctypes.c_int
    lib.capscatter_zone_distance.argtypes = [_vp, _dp, ctypes.c_int32, ctypes.c_int32, _dp]
    lib.capscatter_exclusion_refine.restype = ctypes.c_int
    lib.capscatter_exclusion_refine.argtypes = [_vp, _vp, ctypes.c_double, ctypes.c_double,
                                                ctypes.c_int32, ctypes.POINTER(_vp)]
    lib.capscatter_refined_size.restype = ctypes.c_int
    lib.capscatter_refined_size.argtypes = [_vp, _ip, _ip]
    lib.capscatter_refined_arrays.restype = ctypes.c_int
    lib.capscatter_refined_arrays.argtypes = [_vp, _dp, _ip, _dp]
    lib.capscatter_refined_parents.restype = ctypes.c_int
    lib.capscatter_refined_parents.argtypes = [_vp, _ip, _dp]
    lib.capscatter_split_corners.restype = ctypes.c_int
    lib.capscatter_split_corners.argtypes = [_vp, _dp, ctypes.POINTER(_vp)]
    lib.capscatter_mask_defaults.restype = None
    lib.capscatter_mask_defaults.argtypes = [ctypes.POINTER(MaskOptions)]
    lib.capscatter_mask_evaluate.restype = ctypes.c_int
    lib.capscatter_mask_evaluate.argtypes = [_vp, ctypes.POINTER(MaskOptions), _vp,
                                             ctypes.c_int32, _dp]
    lib.capscatter_refined_free.restype = None
    lib.capscatter_refined_free.argtypes = [_vp]
    lib.capscatter_rpd_options_defaults.restype = None
    lib.capscatter_rpd_options_defaults.argtypes = [ctypes.POINTER(RpdOptions)]
    lib.capscatter_rpd_evaluate.restype = ctypes.c_int
    lib.capscatter_rpd_evaluate.argtypes = [_vp, _dp, _dp, ctypes.c_int32,
                                            ctypes.POINTER(RpdOptions), _dp, _dp, _ip, _dp]
    lib.capscatter_sampler_options_defaults.restype = None
    lib.capscatter_sampler_options_defaults.argtypes = [ctypes.POINTER(SamplerOptions)]
    lib.capscatter_sample.restype = ctypes.c_int
    lib.capscatter_sample.argtypes = [_vp, ctypes.c_int32, _ip, _dp, _dp, _dp, _ip,
                                      ctypes.POINTER(SamplerOptions), ctypes.POINTER(_vp)]
    lib.capscatter_sample_located.restype = ctypes.c_int
    lib.capscatter_sample_located.argtypes = [_vp, ctypes.c_int32, _ip, _dp, _dp, _dp, _ip, _ip,
                                              _dp, ctypes.POINTER(SamplerOptions),
                                              ctypes.POINTER(_vp)]
    lib.capscatter_sample_features.restype = ctypes.c_int
    lib.capscatter_sample_features.argtypes = [_vp, ctypes.c_int32, _ip, _dp, _dp, _dp, _ip, _ip,
                                               _dp, _ip, ctypes.c_int32,
                                               ctypes.POINTER(SamplerOptions),
                                               ctypes.POINTER(_vp)]
    lib.capscatter_feature_edges.restype = ctypes.c_int
    lib.capscatter_feature_edges.argtypes = [_vp, ctypes.c_double, ctypes.c_int32,
                                             ctypes.POINTER(ctypes.c_int64), _ip]
    lib.capscatter_result_free.restype = None
    lib.capscatter_result_free.argtypes = [_vp]
    lib.capscatter_result_count.restype = ctypes.c_int32
    lib.capscatter_result_count.argtypes = [_vp]
    lib.capscatter_result_samples.restype = ctypes.c_int
    lib.capscatter_result_samples.argtypes = [_vp, _dp, _dp, _dp, _dp, _dp, _ip, _ip, _dp]
    lib.capscatter_rpd_hessian.restype = ctypes.c_int
    lib.capscatter_rpd_hessian.argtypes = [_vp, _dp, _dp, ctypes.c_int32, ctypes.POINTER(RpdOptions),
                                           ctypes.POINTER(ctypes.c_int64), _ip, _dp]
    lib.capscatter_mesh_clip_box.restype = ctypes.c_int
    lib.capscatter_mesh_clip_box.argtypes = [_vp, _dp, ctypes.POINTER(_vp)]
    lib.capscatter_mesh_box_mass.restype = ctypes.c_int
    lib.capscatter_mesh_box_mass.argtypes = [_vp, _dp, _dp]
    lib.capscatter_rpd_reach.restype = ctypes.c_int
    lib.capscatter_rpd_reach.argtypes = [_vp, _dp, _dp, ctypes.c_int32, ctypes.POINTER(RpdOptions),
                                         _dp, _dp, _dp]
    lib.capscatter_mesh_locate.restype = ctypes.c_int
    lib.capscatter_mesh_locate.argtypes = [_vp, _dp, ctypes.c_int32, ctypes.c_int32, _dp, _dp, _ip,
                                           _dp]
    lib.capscatter_window_options_defaults.restype = None
    lib.capscatter_window_options_defaults.argtypes = [ctypes.POINTER(WindowOptions)]
    lib.capscatter_window_solve.restype = ctypes.c_int
    lib.capscatter_window_solve.argtypes = [_vp, _dp, _dp, _dp, ctypes.POINTER(ctypes.c_uint8),
                                            ctypes.c_int32, ctypes.POINTER(WindowOptions), _dp, _dp,
                                            _dp, _dp]
    lib.capscatter_result_stats_json.restype = ctypes.c_int
    lib.capscatter_result_stats_json.argtypes = [_vp, ctypes.c_char_p, ctypes.c_size_t,
                                                 ctypes.POINTER(ctypes.c_size_t)]


def load():
    """Load the library once; returns it or None (then ``load_error()`` says why)."""
    global _lib, _load_error
    if _lib is not None:
        return _lib
    path = library_path()
    if not os.path.isfile(path):
        _load_error = ("libcapscatter not found at %s: build the project (cmake) so the library "
                       "is copied into the add-on's lib/ folder" % path)
        return None
    try:
        lib = ctypes.CDLL(path)
        lib.capscatter_abi_version.restype = ctypes.c_int
        lib.capscatter_abi_version.argtypes = []
        abi = lib.capscatter_abi_version()
    except (OSError, AttributeError) as ex:
        _load_error = "cannot load libcapscatter (%s): %s" % (path, ex)
        return None
    if abi != ABI_VERSION:
        _load_error = ("libcapscatter ABI version %d does not match the add-on's %d: rebuild the "
                       "library and the add-on from the same sources" % (abi, ABI_VERSION))
        return None
    try:
        _declare(lib)
    except AttributeError as ex:
        _load_error = "libcapscatter at %s lacks a function: %s" % (path, ex)
        return None
    _lib = lib
    _load_error = None
    return lib


def load_error():
    """Why the library is unavailable ("" when it is loaded)."""
    if load() is not None:
        return ""
    return _load_error or "libcapscatter is not available"


def version():
    lib = load()
    return lib.capscatter_version().decode() if lib else ""


def _require():
    lib = load()
    if lib is None:
        raise NativeError(-1, load_error())
    return lib


def _ptr(array, ctype):
    if array is None:
        return None
    return array.ctypes.data_as(ctypes.POINTER(ctype))


def _check(lib, status):
    if status != 0:
        msg = (lib.capscatter_last_error() or b"").decode("utf-8", "replace")
        raise NativeError(status, msg or STATUS_NAMES.get(status, "error %d" % status))


class Zone:
    """Geometry to measure distances to (capscatter_zone_*): vertices (n x 3), triangles
    (m x 3) and edges (k x 2); vertices that neither uses are points."""

    def __init__(self, vertices, triangles=None, edges=None):
        lib = _require()
        self._lib = lib
        v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
        t = np.ascontiguousarray(np.zeros((0, 3)) if triangles is None else triangles,
                                 dtype=np.int32).reshape(-1, 3)
        e = np.ascontiguousarray(np.zeros((0, 2)) if edges is None else edges,
                                 dtype=np.int32).reshape(-1, 2)
        handle = _vp()
        _check(lib, lib.capscatter_zone_create(_ptr(v, ctypes.c_double), len(v),
                                               _ptr(t, ctypes.c_int32), len(t),
                                               _ptr(e, ctypes.c_int32), len(e),
                                               ctypes.byref(handle)))
        self._handle = handle

    def close(self):
        if getattr(self, "_handle", None):
            self._lib.capscatter_zone_free(self._handle)
            self._handle = None

    def __del__(self):
        self.close()

    def distances(self, points, threads=0):
        """Distance of each point (n x 3) to the zone."""
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.empty(len(p), np.float64)
        _check(self._lib, self._lib.capscatter_zone_distance(
            self._handle, _ptr(p, ctypes.c_double), len(p), int(threads),
            _ptr(out, ctypes.c_double)))
        return out


class Mesh:
    """An immutable native surface mesh (world-space vertices, triangles, per-vertex density)."""

    def __init__(self, vertices, triangles, density=None):
        lib = _require()
        self._lib = lib
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
        self.triangles = np.ascontiguousarray(triangles, dtype=np.int32).reshape(-1, 3)
        self.density = (None if density is None
                        else np.ascontiguousarray(density, dtype=np.float64).reshape(-1))
        handle = _vp()
        _check(lib, lib.capscatter_mesh_create(
            _ptr(self.vertices, ctypes.c_double), len(self.vertices),
            _ptr(self.triangles, ctypes.c_int32), len(self.triangles),
            _ptr(self.density, ctypes.c_double), ctypes.byref(handle)))
        self._handle = handle

    @classmethod
    def _adopt(cls, lib, handle):
        """A Mesh owning a handle the library made (its arrays stay inside the library)."""
        mesh = cls.__new__(cls)
        mesh._lib = lib
        mesh._handle = handle
        mesh.vertices = mesh.triangles = mesh.density = None
        return mesh

    def close(self):
        if getattr(self, "_handle", None):
            self._lib.capscatter_mesh_free(self._handle)
            self._handle = None

    def __del__(self):
        self.close()

    def measure(self):
        area = ctypes.c_double()
        mass = ctypes.c_double()
        _check(self._lib, self._lib.capscatter_mesh_measure(self._handle, ctypes.byref(area),
                                                            ctypes.byref(mass)))
        return area.value, mass.value

    def density_lfs(self, strength):
        """The adaptive density (lfs_min / lfs)^(2 strength) per vertex (capscatter_density_lfs);
        it depends on the geometry only, not on this mesh's density."""
        rho = np.empty(len(self.vertices), np.float64)
        _check(self._lib, self._lib.capscatter_density_lfs(self._handle, float(strength), None,
                                                           _ptr(rho, ctypes.c_double)))
        return rho

    def exclude(self, zone, distance, tolerance, threads=0, parents=False):
        """This mesh refined near ``zone`` with zero density within ``distance`` of it
        (capscatter_exclusion_refine): (vertices, triangles, density) arrays, and with
        ``parents`` also (parent_face, corner_uv) (see _derived)."""
        out = _vp()
        _check(self._lib, self._lib.capscatter_exclusion_refine(
            self._handle, zone._handle, float(distance), float(tolerance), int(threads),
            ctypes.byref(out)))
        return self._derived(out, parents)

    def split_corners(self, corner_values, parents=False):
        """(vertices, triangles, density) carrying per-corner values (n_triangles x 3)
        exactly (capscatter_split_corners), and with ``parents`` also (parent_face,
        corner_uv) (see _derived)."""
        c = np.ascontiguousarray(corner_values, dtype=np.float64).reshape(-1)
        out = _vp()
        _check(self._lib, self._lib.capscatter_split_corners(
            self._handle, _ptr(c, ctypes.c_double), ctypes.byref(out)))
        return self._derived(out, parents)

    def feature_edges(self, angle=None, boundary=False):
        """The edges whose two triangles' normals differ by more than ``angle`` degrees (None:
        none by angle) and, with ``boundary``, the open-boundary edges
        (capscatter_feature_edges): k x 2 int32, (a, b) with a < b, sorted."""
        lib = self._lib
        a = -1.0 if angle is None else float(angle)
        count = ctypes.c_int64()
        _check(lib, lib.capscatter_feature_edges(self._handle, a, 1 if boundary else 0,
                                                 ctypes.byref(count), None))
        edges = np.empty((count.value, 2), np.int32)
        if count.value:
            _check(lib, lib.capscatter_feature_edges(self._handle, a, 1 if boundary else 0,
                                                     ctypes.byref(count),
                                                     _ptr(edges, ctypes.c_int32)))
        return edges

    def mask(self, kind, low=0.0, high=0.0, falloff=0.0, z_offset=0.0, zone=None, threads=0):
        """A density mask at every triangle corner (capscatter_mask_evaluate): n_triangles x 3."""
        lib = self._lib
        opts = MaskOptions()
        lib.capscatter_mask_defaults(ctypes.byref(opts))
        opts.kind, opts.low, opts.high = int(kind), float(low), float(high)
        opts.falloff, opts.z_offset = float(falloff), float(z_offset)
        out = np.empty((len(self.triangles), 3), np.float64)
        _check(lib, lib.capscatter_mask_evaluate(
            self._handle, ctypes.byref(opts), None if zone is None else zone._handle,
            int(threads), _ptr(out, ctypes.c_double)))
        return out

    def _derived(self, out, parents=False):
        """The arrays of a derived mesh (vertices, triangles, density), freeing it; with
        ``parents`` also each triangle's parent_face [n] and its corners' corner_uv [n, 3, 2]
        there (capscatter_refined_parents)."""
        lib = self._lib
        try:
            nv, nt = ctypes.c_int32(), ctypes.c_int32()
            _check(lib, lib.capscatter_refined_size(out, ctypes.byref(nv), ctypes.byref(nt)))
            v = np.empty((nv.value, 3), np.float64)
            t = np.empty((nt.value, 3), np.int32)
            d = np.empty(nv.value, np.float64)
            _check(lib, lib.capscatter_refined_arrays(out, _ptr(v, ctypes.c_double),
                                                      _ptr(t, ctypes.c_int32),
                                                      _ptr(d, ctypes.c_double)))
            if parents:
                face = np.empty(nt.value, np.int32)
                uv = np.empty((nt.value, 3, 2), np.float64)
                _check(lib, lib.capscatter_refined_parents(out, _ptr(face, ctypes.c_int32),
                                                           _ptr(uv, ctypes.c_double)))
        finally:
            lib.capscatter_refined_free(out)
        return (v, t, d, face, uv) if parents else (v, t, d)

    def rpd_hessian(self, sites, weights=None, threads=0):
        """Couplings c_ij of the Newton Hessian (capscatter_rpd_hessian): pairs [p, 2] (i < j,
        sorted) and values [p]."""
        lib = self._lib
        sites = np.ascontiguousarray(sites, dtype=np.float64).reshape(-1, 3)
        w = None if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
        opts = RpdOptions()
        lib.capscatter_rpd_options_defaults(ctypes.byref(opts))
        opts.threads = threads
        # One evaluation when the guess holds every pair (a surface diagram has about 3 per
        # site), a second one with the count the first call reports otherwise.
        guess = 4 * len(sites) + 64
        for _ in range(2):
            count = ctypes.c_int64(guess)
            pairs = np.empty((guess, 2), np.int32)
            values = np.empty(guess, np.float64)
            status = lib.capscatter_rpd_hessian(
                self._handle, _ptr(sites, ctypes.c_double), _ptr(w, ctypes.c_double), len(sites),
                ctypes.byref(opts), ctypes.byref(count), _ptr(pairs, ctypes.c_int32),
                _ptr(values, ctypes.c_double))
            if status == 0:
                return pairs[:count.value].copy(), values[:count.value].copy()
            if count.value <= guess:
                break
            guess = count.value
        _check(lib, status)

    def rpd_reach(self, sites, weights=None, box=None, threads=0):
        """Reach of every restricted cell (capscatter_rpd_reach): the largest distance [n] from
        site i to a point of its cell (0 for an empty cell), and with an xy ``box`` (x0, x1, y0,
        y1) also the same over the part of each cell over the box: (reach, box_reach)."""
        lib = self._lib
        sites = np.ascontiguousarray(sites, dtype=np.float64).reshape(-1, 3)
        w = None if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
        b = None if box is None else np.ascontiguousarray(box, dtype=np.float64).reshape(4)
        opts = RpdOptions()
        lib.capscatter_rpd_options_defaults(ctypes.byref(opts))
        opts.threads = threads
        reach = np.empty(len(sites), np.float64)
        box_reach = None if box is None else np.empty(len(sites), np.float64)
        _check(lib, lib.capscatter_rpd_reach(self._handle, _ptr(sites, ctypes.c_double),
                                             _ptr(w, ctypes.c_double), len(sites), ctypes.byref(opts),
                                             _ptr(b, ctypes.c_double), _ptr(reach, ctypes.c_double),
                                             _ptr(box_reach, ctypes.c_double)))
        return reach if box is None else (reach, box_reach)

    def clip_box(self, box):
        """The surface over the xy box (x0, x1, y0, y1), infinite bounds allowed, as a new Mesh
        (capscatter_mesh_clip_box: exact clipping, density interpolated)."""
        b = np.ascontiguousarray(box, dtype=np.float64).reshape(4)
        handle = _vp()
        _check(self._lib, self._lib.capscatter_mesh_clip_box(
            self._handle, _ptr(b, ctypes.c_double), ctypes.byref(handle)))
        return Mesh._adopt(self._lib, handle)

    def box_mass(self, box):
        """The mass of the surface over the xy box (capscatter_mesh_box_mass; 0 when none)."""
        b = np.ascontiguousarray(box, dtype=np.float64).reshape(4)
        mass = ctypes.c_double()
        _check(self._lib, self._lib.capscatter_mesh_box_mass(
            self._handle, _ptr(b, ctypes.c_double), ctypes.byref(mass)))
        return mass.value

    def locate(self, points, threads=0):
        """Closest points of the surface: (positions [n, 3], normals [n, 3], faces [n],
        barycentric [n, 2]) as the sampler reports its samples (capscatter_mesh_locate)."""
        q = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        n = len(q)
        pos, nrm = np.empty((n, 3), np.float64), np.empty((n, 3), np.float64)
        faces, bary = np.empty(n, np.int32), np.empty((n, 2), np.float64)
        _check(self._lib, self._lib.capscatter_mesh_locate(
            self._handle, _ptr(q, ctypes.c_double), n, int(threads), _ptr(pos, ctypes.c_double),
            _ptr(nrm, ctypes.c_double), _ptr(faces, ctypes.c_int32), _ptr(bary, ctypes.c_double)))
        return pos, nrm, faces, bary

    def rpd(self, sites, weights=None, threads=0):
        """Restricted power diagram: (masses, centroids, valences, energy)."""
        lib = self._lib
        sites = np.ascontiguousarray(sites, dtype=np.float64).reshape(-1, 3)
        n = len(sites)
        w = None if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
        opts = RpdOptions()
        lib.capscatter_rpd_options_defaults(ctypes.byref(opts))
        opts.threads = threads
        masses = np.empty(n, np.float64)
        centroids = np.empty((n, 3), np.float64)
        valences = np.empty(n, np.int32)
        energy = ctypes.c_double()
        _check(lib, lib.capscatter_rpd_evaluate(
            self._handle, _ptr(sites, ctypes.c_double), _ptr(w, ctypes.c_double), n,
            ctypes.byref(opts), _ptr(masses, ctypes.c_double), _ptr(centroids, ctypes.c_double),
            _ptr(valences, ctypes.c_int32), ctypes.byref(energy)))
        return masses, centroids, valences, energy.value


class Result:
    """Arrays copied out of a capscatter_result (the native handle is freed at once)."""

    __slots__ = ("positions", "normals", "weights", "capacities", "masses", "groups", "faces",
                 "barycentric", "stats")


def _set_progress(opts, progress):
    """Install ``progress(phase, fraction) -> bool`` (True cancels) in an options struct; returns
    the list that receives an exception the callback raised (it then cancels the call)."""
    raised = []
    if progress is not None:
        def _cb(_user, phase, fraction):
            try:
                return 1 if progress((phase or b"").decode("utf-8", "replace"), fraction) else 0
            except BaseException as ex:  # never let a Python exception unwind through C
                raised.append(ex)
                return 1
        opts.progress = PROGRESS_FN(_cb)
    return raised


def window_solve(mesh, sites, weights, targets, held, tolerance=None, lloyd_rounds=0, threads=0,
                 progress=None, randomness=False, seed=0):
    """capscatter_window_solve: the free samples (held == 0) solved among the held ones on the
    window surface ``mesh`` (randomness: the sampler's randomness improvement after the Lloyd
    rounds, drawn from ``seed``). Returns (positions [n, 3], weights [n], masses [n], max relative
    capacity error of the free samples). Raises NativeError (status 4 on cancel)."""
    lib = mesh._lib
    x = np.ascontiguousarray(sites, dtype=np.float64).reshape(-1, 3)
    n = len(x)
    w = np.ascontiguousarray(weights, dtype=np.float64).reshape(n)
    t = np.ascontiguousarray(targets, dtype=np.float64).reshape(n)
    h = np.ascontiguousarray(held, dtype=np.uint8).reshape(n)
    opts = WindowOptions()
    lib.capscatter_window_options_defaults(ctypes.byref(opts))
    opts.threads = int(threads)
    opts.lloyd_rounds = int(lloyd_rounds)
    opts.randomness = 1 if randomness else 0
    opts.seed = int(seed)
    if tolerance is not None:
        opts.tolerance = float(tolerance)
    raised = _set_progress(opts, progress)
    pos, w_out, m_out = np.empty((n, 3), np.float64), np.empty(n, np.float64), np.empty(n, np.float64)
    err = ctypes.c_double()
    status = lib.capscatter_window_solve(
        mesh._handle, _ptr(x, ctypes.c_double), _ptr(w, ctypes.c_double), _ptr(t, ctypes.c_double),
        _ptr(h, ctypes.c_uint8), n, ctypes.byref(opts), _ptr(pos, ctypes.c_double),
        _ptr(w_out, ctypes.c_double), _ptr(m_out, ctypes.c_double), ctypes.byref(err))
    if raised:
        raise raised[0]
    _check(lib, status)
    return pos, w_out, m_out, err.value


def sample(mesh, group_counts, group_capacity=None, init_positions=None, init_weights=None,
           init_groups=None, seed=0, tolerance=None, max_rounds=None, randomness=None,
           threads=0, progress=None, init_faces=None, init_barycentric=None,
           feature_edges=None):
    """Run capscatter_sample, or capscatter_sample_located when the initial samples come with
    their triangles ``init_faces`` and (u, v) ``init_barycentric`` (a warm start placed without
    a search), or capscatter_sample_features (the same, with feature curves) when
    ``feature_edges`` (k x 2 mesh vertex pairs) is given. ``progress(phase, fraction) -> bool``
    returns True to cancel.

    Raises NativeError (status 4 on cancel). Exceptions raised by ``progress`` cancel the run
    and are re-raised here."""
    lib = mesh._lib
    counts = np.ascontiguousarray(group_counts, dtype=np.int32)
    caps = None if group_capacity is None else np.ascontiguousarray(group_capacity, np.float64)
    ipos = None if init_positions is None else np.ascontiguousarray(init_positions, np.float64)
    iw = None if init_weights is None else np.ascontiguousarray(init_weights, np.float64)
    ig = None if init_groups is None else np.ascontiguousarray(init_groups, np.int32)
    opts = SamplerOptions()
    lib.capscatter_sampler_options_defaults(ctypes.byref(opts))
    opts.struct_size = ctypes.sizeof(SamplerOptions)
    opts.threads = int(threads)
    opts.seed = int(seed) & 0xFFFFFFFFFFFFFFFF
    if tolerance is not None:
        opts.tolerance = float(tolerance)
    if max_rounds is not None:
        opts.max_rounds = int(max_rounds)
    if randomness is not None:
        opts.randomness = 1 if randomness else 0
    raised = _set_progress(opts, progress)
    handle = _vp()
    args = (mesh._handle, len(counts), _ptr(counts, ctypes.c_int32), _ptr(caps, ctypes.c_double),
            _ptr(ipos, ctypes.c_double), _ptr(iw, ctypes.c_double), _ptr(ig, ctypes.c_int32))
    if feature_edges is not None:
        fe = np.ascontiguousarray(feature_edges, np.int32).reshape(-1, 2)
        located = init_faces is not None
        ifaces = np.ascontiguousarray(init_faces, np.int32) if located else None
        ibary = np.ascontiguousarray(init_barycentric, np.float64) if located else None
        status = lib.capscatter_sample_features(
            *args, _ptr(ifaces, ctypes.c_int32), _ptr(ibary, ctypes.c_double),
            _ptr(fe, ctypes.c_int32) if len(fe) else None, len(fe), ctypes.byref(opts),
            ctypes.byref(handle))
    elif init_faces is not None:
        ifaces = np.ascontiguousarray(init_faces, np.int32)
        ibary = np.ascontiguousarray(init_barycentric, np.float64)
        status = lib.capscatter_sample_located(
            *args, _ptr(ifaces, ctypes.c_int32), _ptr(ibary, ctypes.c_double),
            ctypes.byref(opts), ctypes.byref(handle))
    else:
        status = lib.capscatter_sample(*args, ctypes.byref(opts), ctypes.byref(handle))
    if raised:
        if handle:
            lib.capscatter_result_free(handle)
        raise raised[0]
    _check(lib, status)
    try:
        n = lib.capscatter_result_count(handle)
        r = Result()
        r.positions = np.empty((n, 3), np.float64)
        r.normals = np.empty((n, 3), np.float64)
        r.weights = np.empty(n, np.float64)
        r.capacities = np.empty(n, np.float64)
        r.masses = np.empty(n, np.float64)
        r.groups = np.empty(n, np.int32)
        r.faces = np.empty(n, np.int32)
        r.barycentric = np.empty((n, 2), np.float64)
        _check(lib, lib.capscatter_result_samples(
            handle, _ptr(r.positions, ctypes.c_double), _ptr(r.normals, ctypes.c_double),
            _ptr(r.weights, ctypes.c_double), _ptr(r.capacities, ctypes.c_double),
            _ptr(r.masses, ctypes.c_double), _ptr(r.groups, ctypes.c_int32),
            _ptr(r.faces, ctypes.c_int32), _ptr(r.barycentric, ctypes.c_double)))
        needed = ctypes.c_size_t()
        r.stats = {}
        if lib.capscatter_result_stats_json(handle, None, 0, ctypes.byref(needed)) == 0:
            buf = ctypes.create_string_buffer(max(int(needed.value), 1))
            if lib.capscatter_result_stats_json(handle, buf, len(buf), None) == 0:
                try:
                    r.stats = json.loads(buf.value.decode("utf-8", "replace") or "{}")
                except ValueError:
                    r.stats = {}
    finally:
        lib.capscatter_result_free(handle)
    return r
