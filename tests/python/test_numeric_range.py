"""Sizes and magnitudes at the edge of double precision: every command either works (finite
numbers, valid JSON) or gives one line naming what to scale, never a hang, an `inf` in the
output or a misleading message. The library's ranges are defined in native/src/surface_mesh.h.

The CLI is $CAPSCATTER_BUILD/bin/capscatter (CAPSCATTER_BUILD defaults to <repo>/build)."""

import ctypes as C
import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rpd_reference as ref  # noqa: E402
from cli_common import load_library, run, write_off  # noqa: E402


def grid(n=10):
    xs, ys = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    V = np.stack([xs.ravel(), ys.ravel(), 0.1 * np.sin(3 * xs.ravel())], 1)
    F = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            F += [(a, a + 1, a + n + 1), (a, a + n + 1, a + n)]
    return V, np.array(F)


def one_line_error(p, *needles):
    assert p.returncode != 0, p.stdout
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "error:" in lines[0], p.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def scaled_mesh(tmp_path, scale):
    V, F = grid()
    path = tmp_path / f"grid_{scale:g}.off"
    write_off(path, V * scale, F)
    return path


def density_mesh(tmp_path, rho):
    V, F = grid()
    path = tmp_path / f"dens_{rho:g}.ply"
    ref.write_ply_points(str(path), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                     ("z", "double", V[:, 2]), ("density", "double", np.full(len(V), rho))],
                         faces=F)
    return path


def sites_file(tmp_path, X, W=None):
    path = tmp_path / "sites.ply"
    cols = [("x", "double", X[:, 0]), ("y", "double", X[:, 1]), ("z", "double", X[:, 2])]
    if W is not None:
        cols.append(("weight", "double", W))
    ref.write_ply_points(str(path), cols)
    return path


@pytest.mark.parametrize("scale", [1e-45, 1e55])
def test_tiny_and_huge_meshes_work(tmp_path, scale):
    """Far from 1 in both directions, the sampler and the metrics give finite, valid results."""
    mesh, out = scaled_mesh(tmp_path, scale), tmp_path / "o.ply"
    run("sample", mesh, "-n", 20, "-o", out, check=True)
    m = json.loads(run("metrics", mesh, out, "--json", check=True).stdout)
    assert m["max_rel_capacity_error"] < 1e-4 and m["empty_cells"] == 0
    assert 0 < m["total_area"] < float("inf") and m["delta_min"] > 0.5


@pytest.mark.parametrize("scale, needle", [(1e77, "scale the mesh down"), (1e150, "scale the mesh down"),
                                           (1e-80, "too small"), (1e-150, "too small"),
                                           (1e-55, "scale up the mesh")])
def test_meshes_beyond_the_range_are_refused_by_every_command(tmp_path, scale, needle):
    mesh, out = scaled_mesh(tmp_path, scale), tmp_path / "o.ply"
    sites = sites_file(tmp_path, np.array([[0.5, 0.5, 0.0], [0.2, 0.3, 0.0]]) * scale)
    one_line_error(run("sample", mesh, "-n", 20, "-o", out), needle)
    one_line_error(run("cells", mesh, sites, "-o", out), needle)
    msg = one_line_error(run("metrics", mesh, sites, "--json"), needle)
    assert "non-finite" not in msg and not out.exists()


@pytest.mark.parametrize("rho, needle", [(1e-320, "scale up the density"), (1e-200, "scale up the density"),
                                         (1e300, "scale down the density"),
                                         (1.7e308, "scale down the density")])
def test_densities_beyond_the_range_are_refused(tmp_path, rho, needle):
    mesh, out = density_mesh(tmp_path, rho), tmp_path / "o.ply"
    sites = sites_file(tmp_path, np.array([[0.5, 0.5, 0.0], [0.2, 0.3, 0.0]]))
    one_line_error(run("sample", mesh, "-n", 20, "--density", "density", "-o", out), needle)
    one_line_error(run("cells", mesh, sites, "--density", "density", "-o", out), needle)
    one_line_error(run("metrics", mesh, sites, "--density", "density", "--json"), needle)
    assert not out.exists()


def test_extreme_but_representable_density_works(tmp_path):
    mesh, out = density_mesh(tmp_path, 1e-80), tmp_path / "o.ply"
    run("sample", mesh, "-n", 20, "--density", "density", "-o", out, check=True)
    m = json.loads(run("metrics", mesh, out, "--density", "density", "--json", check=True).stdout)
    assert m["max_rel_capacity_error"] < 1e-4 and 0 < m["total_mass"] < 1e-70


def test_capacity_ratio_beyond_epsilon_is_refused(tmp_path):
    mesh, out = scaled_mesh(tmp_path, 1.0), tmp_path / "o.ply"
    msg = one_line_error(run("sample", mesh, "--groups", "1e308:5,1e-308:5", "-o", out), "differ by more than")
    assert "null" not in msg and not out.exists()


def test_huge_capacities_with_a_sane_ratio_work(tmp_path):
    """Only ratios matter: capacities 2^1023 and 2^1021 (their sum overflows) give the bytes of
    4:1."""
    mesh, a, b = scaled_mesh(tmp_path, 1.0), tmp_path / "a.ply", tmp_path / "b.ply"
    run("sample", mesh, "--groups", f"{2.0 ** 1023!r}:5,{2.0 ** 1021!r}:15", "-o", a, check=True)
    run("sample", mesh, "--groups", "4:5,1:15", "-o", b, check=True)
    ta, tb = ref.read_ply_points(str(a)), ref.read_ply_points(str(b))
    for key in ("x", "y", "z", "weight", "group"):
        assert np.array_equal(ta[key], tb[key]), key


@pytest.mark.parametrize("X, W, needle", [
    ([[0.5, 0.5, 0], [1e300, -1e300, 0]], None, "times its size"),
    ([[0.5, 0.5, 0], [1e7, 0, 0]], None, "times its size"),
    ([[0.5, 0.5, 0], [0.2, 0.2, 0]], [0.0, 1e300], "weight of site 1"),
])
def test_sites_far_beyond_the_mesh_are_refused(tmp_path, X, W, needle):
    mesh, out = scaled_mesh(tmp_path, 1.0), tmp_path / "o.ply"
    sites = sites_file(tmp_path, np.array(X, float), None if W is None else np.array(W))
    one_line_error(run("cells", mesh, sites, "-o", out), needle)
    p = run("metrics", mesh, sites, "--json")
    one_line_error(p, needle)
    assert p.stdout == "" and not out.exists()


def test_far_sites_within_the_reach_give_finite_json(tmp_path):
    mesh = scaled_mesh(tmp_path, 1.0)
    sites = sites_file(tmp_path, np.array([[0.5, 0.5, 0], [0.2, 0.3, 0], [1e5, -1e5, 3e5]]))
    m = json.loads(run("metrics", mesh, sites, "--json", check=True).stdout)
    assert m["empty_cells"] == 1 and np.isfinite(m["capacity_variance"])


def test_abi_refuses_far_sites_and_weights_and_leaves_outputs():
    L = load_library()
    dp, ip = C.POINTER(C.c_double), C.POINTER(C.c_int32)
    L.capscatter_rpd_evaluate.argtypes = [C.c_void_p, dp, dp, C.c_int32, C.c_void_p, dp, dp, ip, dp]
    V, F = grid()
    Vc = np.ascontiguousarray(V, float)
    Fc = np.ascontiguousarray(F, np.int32)
    mesh = C.c_void_p()
    assert L.capscatter_mesh_create(Vc.ctypes.data_as(dp), len(V), Fc.ctypes.data_as(ip), len(F), None,
                                    C.byref(mesh)) == 0
    try:
        for X, W in (([[0.5, 0.5, 0], [-1e300, 0, 0]], [0.0, 0.0]), ([[0.5, 0.5, 0], [0.2, 0.2, 0]], [0.0, -1e200])):
            X, W = np.ascontiguousarray(X, float), np.ascontiguousarray(W, float)
            mass = np.full(2, 7.0)
            status = L.capscatter_rpd_evaluate(mesh, X.ctypes.data_as(dp), W.ctypes.data_as(dp), 2, None,
                                               mass.ctypes.data_as(dp), None, None, None)
            assert status == 1, L.capscatter_last_error()
            assert b"site 1" in L.capscatter_last_error()
            assert np.all(mass == 7.0), "outputs are written only on success"
    finally:
        L.capscatter_mesh_free(mesh)


def test_mesh_freed_without_any_evaluation_in_a_fresh_process():
    """tbbmalloc's cache cleanup ran on mesh_free even when nothing was ever allocated through it,
    and crashed; a fresh process that only creates and frees a mesh (or whose sampler call fails
    in validation) must exit cleanly."""
    import subprocess
    code = ("import sys, ctypes as C, numpy as np; sys.path.insert(0, %r); from cli_common import load_library;"
            "L = load_library(); dp, ip = C.POINTER(C.c_double), C.POINTER(C.c_int32);"
            "V = np.ascontiguousarray([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float);"
            "F = np.ascontiguousarray([[0, 1, 2]], np.int32); m = C.c_void_p();"
            "assert L.capscatter_mesh_create(V.ctypes.data_as(dp), 3, F.ctypes.data_as(ip), 1, None, C.byref(m)) == 0;"
            "r = C.c_void_p(); assert L.capscatter_sample(m, 0, None, None, None, None, None, None, C.byref(r)) != 0;"
            "L.capscatter_mesh_free(m); print('clean')") % os.path.dirname(os.path.abspath(__file__))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == "clean", p.stderr
