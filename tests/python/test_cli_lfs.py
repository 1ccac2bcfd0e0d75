"""The adaptive density from the local feature size: capscatter_density_lfs through ctypes, the
CLI's --density SPEC (PROP, lfs, PROP*lfs) and --lfs-strength, and the acceptance of adaptive
runs on CGAL's meshes: every cell within the tolerance, no empty cell, the same bytes for 1 and 2
threads, and sample counts per region proportional to the integral of the density over it."""

import ctypes as C
import json
import os
import subprocess
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rpd_reference as ref  # noqa: E402
from cli_common import cgal_mesh, load_library, run, write_off  # noqa: E402

OK, INVALID_ARGUMENT = 0, 1


@pytest.fixture(scope="module")
def lib():
    L = load_library()
    dp = C.POINTER(C.c_double)
    L.capscatter_density_lfs.argtypes = [C.c_void_p, C.c_double, dp, dp]
    return L


def lfs_of(L, V, F, strength=1.0):
    """(lfs, rho) per vertex from the library."""
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int32)
    dp = C.POINTER(C.c_double)
    m = C.c_void_p()
    assert L.capscatter_mesh_create(V.ctypes.data_as(dp), len(V), F.ctypes.data_as(C.POINTER(C.c_int32)),
                                    len(F), None, C.byref(m)) == OK
    lfs, rho = np.empty(len(V)), np.empty(len(V))
    try:
        st = L.capscatter_density_lfs(m, strength, lfs.ctypes.data_as(dp), rho.ctypes.data_as(dp))
        assert st == OK, L.capscatter_last_error()
    finally:
        L.capscatter_mesh_free(m)
    return lfs, rho


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    d = tmp_path_factory.mktemp("cgal")
    return {name: cgal_mesh(d, name + ".off") for name in ("elk", "fandisk")}


def test_abi_errors_leave_outputs_untouched(lib, meshes):
    V, F = ref.read_off(meshes["elk"])
    V, F = np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int32)
    dp = C.POINTER(C.c_double)
    m = C.c_void_p()
    assert lib.capscatter_mesh_create(V.ctypes.data_as(dp), len(V), F.ctypes.data_as(C.POINTER(C.c_int32)),
                                      len(F), None, C.byref(m)) == OK
    out = np.full(len(V), -3.0)
    for s in (-0.5, 2.5, float("nan")):
        assert lib.capscatter_density_lfs(m, s, out.ctypes.data_as(dp), out.ctypes.data_as(dp)) == INVALID_ARGUMENT
        assert b"strength" in lib.capscatter_last_error()
    lib.capscatter_mesh_free(m)
    assert lib.capscatter_density_lfs(None, 1.0, out.ctypes.data_as(dp), None) == INVALID_ARGUMENT
    assert (out == -3.0).all()


def test_a_mesh_freed_without_any_evaluation_in_a_fresh_process():
    """capscatter_mesh_free hands cached buffers back to tbbmalloc; in a process that never ran an
    evaluation that must be a no-op, not a crash."""
    code = ("import ctypes as C, sys; sys.path.insert(0, %r); from cli_common import load_library; "
            "L = load_library(); V = (C.c_double * 9)(0, 0, 0, 1, 0, 0, 0, 1, 0); T = (C.c_int32 * 3)(0, 1, 2); "
            "m = C.c_void_p(); assert L.capscatter_mesh_create(V, 3, T, 1, None, C.byref(m)) == 0; "
            "L.capscatter_mesh_free(m); print('freed')") % os.path.dirname(os.path.abspath(__file__))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == "freed", p.stderr


def test_lfs_is_lipschitz_clamped_and_rho_its_power(lib, meshes):
    V, F = ref.read_off(meshes["fandisk"])
    lfs, rho = lfs_of(lib, V, F, 1.0)
    diag = np.linalg.norm(V.max(0) - V.min(0))
    assert lfs.min() >= 0.005 * diag and lfs.max() <= diag
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    length = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    assert (np.abs(lfs[E[:, 0]] - lfs[E[:, 1]]) <= length * (1 + 1e-12)).all()
    np.testing.assert_allclose(rho, (lfs.min() / lfs) ** 2, rtol=1e-14)
    assert rho.max() == 1.0 and rho.min() < 0.05  # a real range: not uniform
    _, half = lfs_of(lib, V, F, 0.5)
    np.testing.assert_allclose(half, np.sqrt(rho), rtol=1e-13)


def test_cli_density_spec_errors(tmp_path, meshes):
    out = tmp_path / "o.ply"
    for spec, needle in [("lfs*lfs", "twice"), ("a*b", "at most one"), ("lfs*", "expects"), ("*lfs", "expects")]:
        r = run("sample", meshes["elk"], "-n", 50, "--density", spec, "-o", out)
        assert r.returncode == 2 and needle in r.stderr, r.stderr
    r = run("sample", meshes["elk"], "-n", 50, "--lfs-strength", "1", "-o", out)
    assert r.returncode == 2 and "--lfs-strength applies only" in r.stderr
    r = run("sample", meshes["elk"], "-n", 50, "--density", "lfs", "--lfs-strength", "3", "-o", out)
    assert r.returncode == 1 and "strength must be in [0, 2]" in r.stderr
    r = run("sample", meshes["elk"], "-n", 50, "--density", "density*lfs", "-o", out)
    assert r.returncode == 1  # an OFF has no vertex property
    assert not out.exists()


def region_check(s, V, F, rho, n_regions=4):
    """Split the faces into n_regions slabs along the longest bounding-box axis, of equal face
    counts; compare each slab's sample count with n times its share of the integral of rho."""
    axis = np.argmax(V.max(0) - V.min(0))
    key = V[F].mean(axis=1)[:, axis]
    order = np.argsort(key, kind="stable")
    region = np.empty(len(F), dtype=int)
    region[order] = np.arange(len(F)) * n_regions // len(F)
    mass = ref._face_areas(V, F) * rho[F].mean(axis=1)
    area = ref._face_areas(V, F)
    share = np.bincount(region, mass, n_regions) / mass.sum()
    area_share = np.bincount(region, area, n_regions) / area.sum()
    count = np.bincount(region[s["face"].astype(int)], minlength=n_regions)
    n = len(s["x"])
    return count, n * share, n * area_share


@pytest.mark.parametrize("name,n", [("elk", 2000), ("fandisk", 2000)])
def test_adaptive_runs_meet_the_acceptance(tmp_path, lib, meshes, name, n):
    mesh = meshes[name]
    a, b = tmp_path / "t1.ply", tmp_path / "t2.ply"
    for out, threads in ((a, 1), (b, 2)):
        r = run("sample", mesh, "-n", n, "--density", "lfs", "--threads", threads, "-o", out)
        assert r.returncode == 0, r.stderr
    assert a.read_bytes() == b.read_bytes()

    r = run("metrics", mesh, a, "--density", "lfs", "--json")
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    assert m["empty_cells"] == 0 and m["max_rel_capacity_error"] <= 1e-4, m

    V, F = ref.read_off(mesh)
    _, rho = lfs_of(lib, V, F)
    count, expected, uniform = region_check(ref.read_ply_points(a), V, F, rho)
    assert (expected > 200).all(), expected  # regions of a few hundred samples
    assert (np.abs(count - expected) <= 0.1 * expected).all(), (count, expected)
    # The test can fail: a uniform sampling would miss at least one region by more than 10%.
    assert (np.abs(uniform - expected) > 0.1 * expected).any(), (uniform, expected)


def test_painted_density_times_lfs(tmp_path, lib, meshes):
    V, F = ref.read_off(meshes["fandisk"])
    axis = np.argmax(V.max(0) - V.min(0))
    t = (V[:, axis] - V[:, axis].min()) / np.ptp(V[:, axis])
    painted = 0.2 + t  # a ramp along the long axis
    mesh = tmp_path / "painted.ply"
    ref.write_ply_points(str(mesh), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]), ("z", "double", V[:, 2]),
                                     ("density", "double", painted)], faces=F)
    out = tmp_path / "o.ply"
    r = run("sample", mesh, "-n", 2000, "--density", "density*lfs", "--lfs-strength", "2", "-o", out)
    assert r.returncode == 0, r.stderr
    r = run("metrics", mesh, out, "--density", "lfs*density", "--lfs-strength", "2", "--json")
    m = json.loads(r.stdout)
    assert m["empty_cells"] == 0 and m["max_rel_capacity_error"] <= 1e-4, m
    _, rho = lfs_of(lib, V, F, 2.0)
    count, expected, _ = region_check(ref.read_ply_points(out), V, F, painted * rho)
    assert (np.abs(count - expected) <= 0.1 * expected).all(), (count, expected)
    # The test can fail: the product differs by more than 10% from either factor alone, and from
    # the product with the default strength.
    _, default_strength = lfs_of(lib, V, F, 1.0)
    for other in (rho, painted, painted * default_strength):
        _, wrong, _ = region_check(ref.read_ply_points(out), V, F, other)
        assert (np.abs(wrong - expected) > 0.1 * expected).any(), (wrong, expected)
