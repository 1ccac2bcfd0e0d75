"""`capscatter sample` (issue 3): determinism across thread counts, samples on the surface,
exact group counts, capacities re-evaluated independently with `capscatter cells`, tolerance
1e-8, warm start, polygon faces, every bad input, and cancel through the C ABI (ctypes).

The CLI is $CAPSCATTER_BUILD/bin/capscatter (CAPSCATTER_BUILD defaults to <repo>/build)."""

import ctypes as C
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rpd_reference as ref  # noqa: E402
from cli_common import cgal_mesh, load_library, run, write_off  # noqa: E402


def icosphere(levels, radius=1.0, center=(0, 0, 0)):
    t = (1 + 5 ** 0.5) / 2
    V = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    F = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
         (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    V = [np.array(v, float) for v in V]
    for _ in range(levels):
        mid, G = {}, []

        def m(a, b):
            k = (min(a, b), max(a, b))
            if k not in mid:
                V.append((V[a] + V[b]) / 2)
                mid[k] = len(V) - 1
            return mid[k]
        for a, b, c in F:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            G += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        F = G
    V = np.array([v / np.linalg.norm(v) for v in V]) * radius + np.asarray(center, float)
    return V, np.array(F)


def holed_grid(n=16, z_wave=0.2):
    """Open wavy grid with a square hole (boundaries inside and out)."""
    xs, ys = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
    V = np.stack([xs.ravel(), ys.ravel(), (z_wave * np.sin(3 * xs) * np.cos(2 * ys)).ravel()], 1)
    F = []
    for j in range(n):
        for i in range(n):
            if 6 <= i < 10 and 6 <= j < 10:
                continue
            a, b, c, d = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i
            F += [(a, b, c), (a, c, d)]
    return V, np.array(F)


@pytest.fixture(scope="module")
def sphere_off(tmp_path_factory):
    p = tmp_path_factory.mktemp("m") / "sphere.off"
    write_off(p, *icosphere(3))
    return str(p)


@pytest.fixture(scope="module")
def multi_off(tmp_path_factory):
    """Two spheres far apart plus an open holed grid: three components, closed and open."""
    V1, F1 = icosphere(3)
    V2, F2 = icosphere(2, 0.5, (4, 0, 0))
    V3, F3 = holed_grid()
    V3 = V3 * 2 + np.array([-1, -1, -3])
    V = np.concatenate([V1, V2, V3])
    F = np.concatenate([F1, F2 + len(V1), F3 + len(V1) + len(V2)])
    p = tmp_path_factory.mktemp("m") / "multi.off"
    write_off(p, V, F)
    return str(p), V, F


def samples(path):
    return ref.read_ply_points(path)


def cells_masses(tmp_path, mesh, out_ply, extra=()):
    cells = tmp_path / "cells.ply"
    r = run("cells", mesh, out_ply, "-o", cells, *extra)
    assert r.returncode == 0, r.stderr
    return samples(cells)["mass"]


def check_on_surface(s, V, F):
    X = np.stack([s["x"], s["y"], s["z"]], 1)
    f = s["face"].astype(int)
    u, v = s["u"], s["v"]
    assert (f >= 0).all() and (f < len(F)).all()
    assert (u >= 0).all() and (v >= 0).all() and (u + v <= 1 + 1e-12).all()
    T = V[F[f]]
    P = (1 - u - v)[:, None] * T[:, 0] + u[:, None] * T[:, 1] + v[:, None] * T[:, 2]
    diag = np.linalg.norm(V.max(0) - V.min(0))
    assert np.abs(P - X).max() <= 1e-9 * diag
    N = np.stack([s["nx"], s["ny"], s["nz"]], 1)
    assert np.allclose(np.linalg.norm(N, axis=1), 1, atol=1e-9)


def test_output_columns_and_surface(tmp_path, sphere_off):
    out = tmp_path / "o.ply"
    r = run("sample", sphere_off, "-n", 300, "-o", out, "--stats", tmp_path / "s.json")
    assert r.returncode == 0, r.stderr
    header = open(out, "rb").read(600).split(b"end_header")[0].decode()
    props = [l.split()[1:] for l in header.splitlines() if l.startswith("property")]
    assert props == [["double", "x"], ["double", "y"], ["double", "z"], ["double", "nx"], ["double", "ny"],
                     ["double", "nz"], ["double", "weight"], ["double", "capacity"], ["int", "group"],
                     ["int", "face"], ["double", "u"], ["double", "v"]]
    V, F = icosphere(3)
    check_on_surface(samples(out), V, F)
    import json
    st = json.load(open(tmp_path / "s.json"))
    assert st["n"] == 300 and st["max_rel_capacity_error"] <= 1e-4 and st["empty_cells"] == 0


def test_without_randomness_the_rounds_relax_to_the_regular_ccvt(tmp_path):
    # Paper 4.4: the converged CCVT is mostly hexagonal (valence 6); the default schedule stops
    # the rounds early and perturbs the regular patches, so it is not.
    mesh = tmp_path / "sphere4.off"
    write_off(mesh, *icosphere(4))
    import json
    stats = {}
    for label, extra in (("default", ()), ("regular", ("--no-randomness",))):
        r = run("sample", mesh, "-n", 1000, "-o", tmp_path / f"{label}.ply", "--stats", tmp_path / f"{label}.json",
                *extra)
        assert r.returncode == 0, r.stderr
        stats[label] = json.load(open(tmp_path / f"{label}.json"))
        assert stats[label]["max_rel_capacity_error"] <= 1e-4
    assert stats["regular"]["valence6_share"] >= 0.75
    assert stats["default"]["valence6_share"] <= 0.65
    assert stats["regular"]["rounds"] > stats["default"]["rounds"]


def test_thin_parts_keep_the_minimum_distance(tmp_path):
    # elk: legs and antlers thinner than the spacing, where 3D power cells take area from both
    # sides; the separation step of the randomness improvement keeps delta_min (issue 3, item 2).
    mesh = cgal_mesh(tmp_path, "elk.off")
    out = tmp_path / "elk.ply"
    r = run("sample", mesh, "-n", 1000, "--seed", 3, "-o", out)
    assert r.returncode == 0, r.stderr
    r = run("metrics", mesh, out, "--json")
    assert r.returncode == 0, r.stderr
    import json
    m = json.loads(r.stdout)
    assert m["delta_min"] >= 0.6, m["delta_min"]
    assert m["max_rel_capacity_error"] <= 1e-4 and m["empty_cells"] == 0


def test_threads_do_not_change_bytes(tmp_path, multi_off):
    mesh = multi_off[0]
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    assert run("sample", mesh, "-n", 400, "--seed", 7, "--threads", 1, "-o", a).returncode == 0
    assert run("sample", mesh, "-n", 400, "--seed", 7, "--threads", 2, "-o", b).returncode == 0
    assert open(a, "rb").read() == open(b, "rb").read()


def test_groups_multi_component_targets_met(tmp_path, multi_off):
    mesh, V, F = multi_off
    out = tmp_path / "o.ply"
    r = run("sample", mesh, "-n", 500, "--groups", "1:350,2.5:100,0.5:50", "-o", out)
    assert r.returncode == 0, r.stderr
    s = samples(out)
    g = s["group"].astype(int)
    assert [int((g == k).sum()) for k in range(3)] == [350, 100, 50]
    cap = s["capacity"]
    c0 = cap[g == 0][0]
    assert np.allclose(cap[g == 1], 2.5 * c0, rtol=1e-12) and np.allclose(cap[g == 2], 0.5 * c0, rtol=1e-12)
    tri = V[F]
    total = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    assert abs(cap.sum() - total) <= 1e-9 * total
    m = cells_masses(tmp_path, mesh, out)
    assert (m > 0).all()
    assert (np.abs(m - cap) / cap).max() <= 1e-4
    check_on_surface(s, V, F)


def test_tight_tolerance_with_density(tmp_path):
    V, F = holed_grid(20)
    rho = 0.2 + V[:, 0] ** 2 + 0.5 * V[:, 1]
    mesh = tmp_path / "grid.ply"
    ref.write_ply_points(str(mesh), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                     ("z", "double", V[:, 2]), ("density", "double", rho)], faces=F)
    out = tmp_path / "o.ply"
    r = run("sample", mesh, "-n", 300, "--density", "density", "--tolerance", 1e-8, "-o", out)
    assert r.returncode == 0, r.stderr
    s = samples(out)
    m = cells_masses(tmp_path, mesh, out, ("--density", "density"))
    assert (np.abs(m - s["capacity"]) / s["capacity"]).max() <= 1e-8
    check_on_surface(s, V, F)


def test_zero_density_region_gets_no_sample(tmp_path):
    V, F = holed_grid(16, 0.0)
    rho = (V[:, 0] >= 0.5).astype(float)
    mesh = tmp_path / "half.ply"
    ref.write_ply_points(str(mesh), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                     ("z", "double", V[:, 2]), ("density", "double", rho)], faces=F)
    out = tmp_path / "o.ply"
    assert run("sample", mesh, "-n", 80, "--density", "density", "-o", out).returncode == 0
    s = samples(out)
    # Every sample sits on a triangle that carries density.
    assert (rho[F[s["face"].astype(int)]].max(axis=1) > 0).all()


def test_polygon_faces_index_the_fan_triangles(tmp_path):
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 1.5, 0]], float)
    mesh = tmp_path / "poly.off"
    with open(mesh, "w") as f:  # a quad then a triangle: fan triangles (0,1,2) (0,2,3), then (3,2,4)
        f.write("OFF\n5 2 0\n" + "".join("%g %g %g\n" % tuple(v) for v in V) + "4 0 1 2 3\n3 3 2 4\n")
    out = tmp_path / "o.ply"
    assert run("sample", mesh, "-n", 40, "-o", out).returncode == 0
    check_on_surface(samples(out), V, np.array([[0, 1, 2], [0, 2, 3], [3, 2, 4]]))


def test_warm_start_without_change_keeps_layout(tmp_path, sphere_off):
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    assert run("sample", sphere_off, "-n", 300, "--groups", "1:200,2:100", "-o", a).returncode == 0
    r = run("sample", sphere_off, "--init", a, "-o", b)  # groups and capacities come from a
    assert r.returncode == 0, r.stderr
    sa, sb = samples(a), samples(b)
    for k in ("x", "y", "z", "group", "capacity"):
        assert np.allclose(sa[k], sb[k], rtol=0, atol=1e-12), k


def test_warm_start_after_density_edit(tmp_path):
    V, F = icosphere(4)
    rho = np.ones(len(V))
    base = tmp_path / "base.ply"
    edit = tmp_path / "edit.ply"
    cols = [("x", "double", V[:, 0]), ("y", "double", V[:, 1]), ("z", "double", V[:, 2])]
    ref.write_ply_points(str(base), cols + [("density", "double", rho)], faces=F)
    rho2 = np.where(V[:, 2] > 0.8, 1.05, 1.0)  # a cap of about 10% of the sphere
    ref.write_ply_points(str(edit), cols + [("density", "double", rho2)], faces=F)
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    assert run("sample", base, "-n", 1000, "--density", "density", "-o", a).returncode == 0
    r = run("sample", edit, "--density", "density", "--init", a, "-o", b)
    assert r.returncode == 0, r.stderr
    sa, sb = samples(a), samples(b)
    Xa = np.stack([sa["x"], sa["y"], sa["z"]], 1)
    Xb = np.stack([sb["x"], sb["y"], sb["z"]], 1)
    spacing = np.sqrt(2 * 4 * np.pi / (np.sqrt(3) * 1000))
    outside = Xa[:, 2] < 0.6
    assert np.median(np.linalg.norm(Xa - Xb, axis=1)[outside]) < 0.1 * spacing
    m = cells_masses(tmp_path, edit, b, ("--density", "density"))
    assert (np.abs(m - sb["capacity"]) / sb["capacity"]).max() <= 1e-4


def test_warm_start_after_large_density_edit_relaxes_the_affected_samples(tmp_path):
    V, F = icosphere(4)
    cols = [("x", "double", V[:, 0]), ("y", "double", V[:, 1]), ("z", "double", V[:, 2])]
    base, edit = tmp_path / "base.ply", tmp_path / "edit.ply"
    ref.write_ply_points(str(base), cols + [("density", "double", np.ones(len(V)))], faces=F)
    ref.write_ply_points(str(edit), cols + [("density", "double", np.where(V[:, 2] > 0.7, 3.0, 1.0))], faces=F)
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    assert run("sample", base, "-n", 800, "--density", "density", "-o", a).returncode == 0
    r = run("sample", edit, "--density", "density", "--init", a, "-o", b, "--stats", tmp_path / "s.json")
    assert r.returncode == 0, r.stderr
    import json
    st = json.load(open(tmp_path / "s.json"))
    assert st["warm_start"] and 0 < st["warm_relaxed_samples"] < 800
    sa, sb = samples(a), samples(b)
    Xa = np.stack([sa["x"], sa["y"], sa["z"]], 1)
    Xb = np.stack([sb["x"], sb["y"], sb["z"]], 1)
    moved = np.linalg.norm(Xa - Xb, axis=1) > 1e-12  # re-projection may touch the last bits
    assert moved.sum() == st["warm_relaxed_samples"]  # exactly the relaxed samples moved
    m = cells_masses(tmp_path, edit, b, ("--density", "density"))
    assert (np.abs(m - sb["capacity"]) / sb["capacity"]).max() <= 1e-4


def error_line(r):
    lines = r.stderr.strip().splitlines()
    return len(lines) == 1 and lines[0].startswith("capscatter sample: error: ")


@pytest.mark.parametrize("args", [
    ["-n", "0"],
    ["-n", "-5"],
    ["-n", "abc"],
    ["-n", "10", "--groups", "1:5,2:4"],       # counts do not sum to n
    ["--groups", "0:5"],                       # theta <= 0
    ["--groups", "-1:5"],
    ["--groups", "nan:5"],
    ["--groups", "inf:5"],
    ["--groups", "1:0"],
    ["--groups", "1-5"],
    ["-n", "100000000"],                       # more samples than the mesh can hold sensibly
    ["-n", "10", "--tolerance", "0"],
    ["-n", "10", "--tolerance", "nan"],
    ["-n", "10", "--bogus"],
    [],                                        # no -n
])
def test_bad_arguments(tmp_path, sphere_off, args):
    out = tmp_path / "o.ply"
    r = run("sample", sphere_off, *args, "-o", out)
    assert r.returncode != 0 and error_line(r), r.stderr
    assert not out.exists()


def test_bad_files(tmp_path, sphere_off):
    out = tmp_path / "o.ply"
    for args in (["/nonexistent/mesh.off", "-n", "10"],
                 [sphere_off, "-n", "10", "--init", "/nonexistent/prev.ply"],
                 [sphere_off, "-n", "10", "--density", "density"]):  # OFF has no such property
        r = run("sample", *args, "-o", out)
        assert r.returncode != 0 and error_line(r), r.stderr
        assert not out.exists()
    junk = tmp_path / "junk.off"
    junk.write_text("this is not a mesh\n")
    r = run("sample", junk, "-n", "10", "-o", out)
    assert r.returncode != 0 and error_line(r) and not out.exists()


def test_zero_density_everywhere(tmp_path):
    V, F = icosphere(1)
    mesh = tmp_path / "zero.ply"
    ref.write_ply_points(str(mesh), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                     ("z", "double", V[:, 2]), ("density", "double", np.zeros(len(V)))],
                         faces=F)
    out = tmp_path / "o.ply"
    r = run("sample", mesh, "-n", "10", "--density", "density", "-o", out)
    assert r.returncode != 0 and error_line(r) and not out.exists()


def test_init_count_mismatch(tmp_path, sphere_off):
    a, out = tmp_path / "a.ply", tmp_path / "o.ply"
    assert run("sample", sphere_off, "-n", 50, "-o", a).returncode == 0
    r = run("sample", sphere_off, "-n", 60, "--init", a, "-o", out)
    assert r.returncode != 0 and error_line(r) and not out.exists()


# ---- C ABI: cancel leaves nothing ---------------------------------------------------------------
PROGRESS = C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_char_p, C.c_double)


class SamplerOptions(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("threads", C.c_int32), ("seed", C.c_uint64),
                ("tolerance", C.c_double), ("max_rounds", C.c_int32), ("max_newton_iterations", C.c_int32),
                ("lloyd_init_steps", C.c_int32), ("randomness", C.c_int32), ("warm_start_weights", C.c_int32),
                ("progress", PROGRESS), ("progress_user_data", C.c_void_p)]


@pytest.fixture(scope="module")
def lib():
    L = load_library()
    dp, ip = C.POINTER(C.c_double), C.POINTER(C.c_int32)
    L.capscatter_sampler_options_defaults.argtypes = [C.POINTER(SamplerOptions)]
    L.capscatter_sample.argtypes = [C.c_void_p, C.c_int32, ip, dp, dp, dp, ip, C.POINTER(SamplerOptions),
                                    C.POINTER(C.c_void_p)]
    L.capscatter_result_count.argtypes = [C.c_void_p]
    L.capscatter_result_free.argtypes = [C.c_void_p]
    return L


def test_cancel_returns_cancelled_and_no_result(lib):
    V, F = icosphere(2)
    V = np.ascontiguousarray(V, float)
    F = np.ascontiguousarray(F, np.int32)
    mesh = C.c_void_p()
    assert lib.capscatter_mesh_create(V.ctypes.data_as(C.POINTER(C.c_double)), len(V),
                                      F.ctypes.data_as(C.POINTER(C.c_int32)), len(F), None, C.byref(mesh)) == 0
    calls = []

    def progress(user, phase, fraction):
        calls.append((phase, fraction))
        return 1 if len(calls) >= 3 else 0
    cb = PROGRESS(progress)
    opt = SamplerOptions()
    lib.capscatter_sampler_options_defaults(C.byref(opt))
    assert opt.struct_size == C.sizeof(SamplerOptions) and opt.tolerance == 1e-4
    opt.progress = cb
    counts = (C.c_int32 * 1)(100)
    res = C.c_void_p(12345)
    st = lib.capscatter_sample(mesh, 1, counts, None, None, None, None, C.byref(opt), C.byref(res))
    assert st == 4  # CAPSCATTER_ERROR_CANCELLED
    assert res.value is None
    assert b"cancel" in lib.capscatter_last_error()
    assert len(calls) == 3
    # The same call without cancelling succeeds.
    opt.progress = PROGRESS(lambda u, p, f: 0)
    st = lib.capscatter_sample(mesh, 1, counts, None, None, None, None, C.byref(opt), C.byref(res))
    assert st == 0 and lib.capscatter_result_count(res) == 100
    lib.capscatter_result_free(res)
    lib.capscatter_mesh_free(mesh)
