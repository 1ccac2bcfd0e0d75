"""capscatter_metrics_evaluate through the C ABI (ctypes on $CAPSCATTER_BUILD/lib/libcapscatter.so):
values on a known layout, the struct_size contract (an older caller's smaller struct gets only
the fields it knows), and error codes + messages with outputs left untouched on failure."""

import ctypes as C
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_common import load_library  # noqa: E402

OK, INVALID_ARGUMENT = 0, 1


class Metrics(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("n", C.c_int32), ("empty_cells", C.c_int32),
                ("max_rel_capacity_error", C.c_double), ("rms_rel_capacity_error", C.c_double),
                ("capacity_variance", C.c_double), ("delta_min", C.c_double), ("delta_avg", C.c_double),
                ("valence_histogram", C.c_int32 * 16)]


class RpdOptions(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("threads", C.c_int32)]


@pytest.fixture(scope="module")
def lib():
    L = load_library()
    dp = C.POINTER(C.c_double)
    L.capscatter_metrics_evaluate.argtypes = [C.c_void_p, dp, dp, dp, C.c_int32, C.POINTER(RpdOptions),
                                              C.c_void_p]
    return L


def ptr(a, t=C.c_double):
    return None if a is None else a.ctypes.data_as(C.POINTER(t))


@pytest.fixture(scope="module")
def square(lib):
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    F = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    mesh = C.c_void_p()
    assert lib.capscatter_mesh_create(ptr(V), 4, ptr(F, C.c_int32), 2, None, C.byref(mesh)) == OK
    yield mesh
    lib.capscatter_mesh_free(mesh)


QUAD = np.array([[0.25, 0.25, 0], [0.75, 0.25, 0], [0.25, 0.75, 0], [0.75, 0.75, 0]])


def evaluate(lib, mesh, X, W=None, T=None, out=None, options=None):
    out = out if out is not None else Metrics(struct_size=C.sizeof(Metrics))
    st = lib.capscatter_metrics_evaluate(mesh, ptr(X), ptr(W), ptr(T), len(X) if X is not None else 0,
                                         C.byref(options) if options else None, C.byref(out))
    return st, out


def test_quadrants(lib, square):
    st, m = evaluate(lib, square, QUAD)
    assert st == OK, lib.capscatter_last_error()
    assert m.n == 4 and m.empty_cells == 0
    assert m.max_rel_capacity_error < 1e-13 and m.capacity_variance < 1e-14
    assert list(m.valence_histogram) == [0, 0, 4] + [0] * 13
    spacing = math.sqrt(2 / (math.sqrt(3) * 4))
    assert abs(m.delta_min - 0.5 / spacing) < 1e-13 and abs(m.delta_avg - 0.5 / spacing) < 1e-13


def test_weights_and_targets(lib, square):
    X = np.array([[0.2, 0.5, 0], [0.6, 0.5, 0]])
    st, m = evaluate(lib, square, X)
    assert st == OK and abs(m.max_rel_capacity_error - 0.2) < 1e-13 and abs(m.capacity_variance - 0.1) < 1e-13
    st, m = evaluate(lib, square, X, W=np.array([0.08, 0.0]))
    assert st == OK and m.max_rel_capacity_error < 1e-13
    st, m = evaluate(lib, square, X, T=np.array([0.4, 0.6]))
    assert st == OK and m.max_rel_capacity_error < 1e-13
    o = RpdOptions(C.sizeof(RpdOptions), 1)
    st, m1 = evaluate(lib, square, X, options=o)
    assert st == OK and m1.capacity_variance == evaluate(lib, square, X)[1].capacity_variance


def test_older_smaller_struct_gets_only_its_fields(lib, square):
    buf = (C.c_ubyte * C.sizeof(Metrics))(*([0xAB] * C.sizeof(Metrics)))
    small = Metrics.empty_cells.offset + 4  # an old caller knowing struct_size, n, empty_cells
    C.cast(buf, C.POINTER(C.c_uint32))[0] = small
    st = lib.capscatter_metrics_evaluate(square, ptr(QUAD), None, None, 4, None, C.cast(buf, C.c_void_p))
    assert st == OK, lib.capscatter_last_error()
    m = Metrics.from_buffer(buf)
    assert m.struct_size == small and m.n == 4 and m.empty_cells == 0
    assert bytes(buf[small:]) == bytes([0xAB] * (C.sizeof(Metrics) - small))


@pytest.mark.parametrize("case", ["null_mesh", "null_out", "bad_size", "no_sites", "null_sites",
                                  "nan_site", "zero_target", "nan_weight", "bad_threads"])
def test_errors_leave_output_untouched(lib, square, case):
    X, W, T, mesh, opt = QUAD.copy(), None, None, square, None
    out = Metrics(struct_size=C.sizeof(Metrics), n=-7)
    n = 4
    if case == "null_mesh":
        mesh = None
    elif case == "bad_size":
        out.struct_size = C.sizeof(Metrics) + 8
    elif case == "no_sites":
        n = 0
    elif case == "nan_site":
        X[2, 1] = np.nan
    elif case == "zero_target":
        T = np.array([0.25, 0.25, 0.0, 0.5])
    elif case == "nan_weight":
        W = np.array([0, np.nan, 0, 0.0])
    elif case == "bad_threads":
        opt = RpdOptions(C.sizeof(RpdOptions), -1)
    sites = None if case == "null_sites" else ptr(X)
    target = None if case == "null_out" else C.byref(out)
    st = lib.capscatter_metrics_evaluate(mesh, sites, ptr(W), ptr(T), n, C.byref(opt) if opt else None, target)
    assert st == INVALID_ARGUMENT
    msg = lib.capscatter_last_error().decode()
    assert msg and "\n" not in msg
    assert out.n == -7
