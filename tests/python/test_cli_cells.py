"""`capscatter cells` (C++ engine through the C ABI) against the independent reference evaluator
rpd_reference.py (issue 2, acceptance 2, 4 and 6): random sites on real meshes (CGAL's elk and
fandisk) and on a generated open, multi-component surface, with and without random weights, with
a per-vertex density, hidden and far-away sites; bad input; thread-count independence.

The CLI is $CAPSCATTER_BUILD/bin/capscatter (see cli_common.py)."""

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rpd_reference as ref  # noqa: E402
from cli_common import cgal_mesh, run, surface_points, write_off  # noqa: E402


@pytest.fixture(scope="module")
def elk(tmp_path_factory):
    return cgal_mesh(tmp_path_factory.mktemp("cgal"), "elk.off")


@pytest.fixture(scope="module")
def fandisk(tmp_path_factory):
    return cgal_mesh(tmp_path_factory.mktemp("cgal"), "fandisk.off")


def open_multi_component_mesh():
    """Two wavy grids with a hole each (open boundaries), plus a zero-area triangle."""
    Vs, Fs = [], []
    n = 14
    for comp in range(2):
        xs, ys = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
        z = 0.15 * np.sin(3 * xs + comp) * np.cos(2 * ys)
        V = np.stack([xs.ravel() + 1.5 * comp, ys.ravel(), z.ravel()], axis=1)
        F = []
        for j in range(n):
            for i in range(n):
                if 5 <= i < 8 and 5 <= j < 8:
                    continue  # the hole
                a, b, c, d = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i
                F += [(a, b, c), (a, c, d)]
        off = sum(len(v) for v in Vs)
        Vs.append(V)
        Fs.append(np.array(F) + off)
    V = np.concatenate(Vs)
    F = np.concatenate(Fs + [np.array([[0, 1, 2]])])  # vertices 0, 1, 2 are collinear
    return V, F


def run_cells(tmp_path, mesh, X, W, extra=(), tag="c"):
    sites = tmp_path / f"sites_{tag}.ply"
    cols = [("x", "double", X[:, 0]), ("y", "double", X[:, 1]), ("z", "double", X[:, 2])]
    if W is not None:
        cols.append(("weight", "double", W))
    ref.write_ply_points(str(sites), cols)
    out = tmp_path / f"cells_{tag}.ply"
    p = run("cells", mesh, sites, "-o", out, *extra)
    assert p.returncode == 0, p.stderr
    return ref.read_ply_points(str(out)), out


def compare(V, F, rho, X, W, got, diag, ambiguous=()):
    """Per-site agreement with the reference. `ambiguous` sites are exact duplicates: their
    common cell goes to one copy (the other is empty, so masses still partition the surface);
    the reference gives the whole cell to every copy."""
    want = ref.reference_rpd(V, F, rho, X, W)
    total = ref.mesh_mass(V, F, rho)
    m_ref, m = want["mass"].copy(), got["mass"].copy()
    amb = list(ambiguous)
    if amb:
        assert m[amb].min() == 0.0
        assert abs(m[amb].max() - m_ref[amb[0]]) <= 1e-9 * m_ref[amb[0]]
    keep = np.ones(len(m), bool)
    keep[amb] = False
    nonempty = (m_ref > 0) & keep
    assert np.all(m[~nonempty & keep] == 0.0), "empty cells must be reported with mass 0"
    rel = np.abs(m[nonempty] - m_ref[nonempty]) / m_ref[nonempty]
    assert rel.max() <= 1e-9, f"max relative mass error {rel.max():.3e}"
    assert abs(m.sum() - total) <= 1e-12 * total
    C = np.stack([got["cx"], got["cy"], got["cz"]], axis=1)
    assert np.abs(C[nonempty] - want["centroid"][nonempty]).max() <= 1e-9 * diag
    if not amb:  # (the reference also counts both copies of a duplicate as neighbours)
        assert np.array_equal(got["valence"].astype(int), want["valence"])
    return want


@pytest.mark.parametrize("weighted", [False, True])
def test_elk_random_sites(tmp_path, elk, weighted):
    V, F = ref.read_off(elk)
    rng = np.random.default_rng(11 + weighted)
    X = surface_points(V, F, 300, rng)
    diag = np.linalg.norm(V.max(0) - V.min(0))
    spacing2 = ref.mesh_area(V, F) / len(X)
    W = rng.uniform(-0.3, 0.3, len(X)) * spacing2 if weighted else None
    got, _ = run_cells(tmp_path, elk, X, W)
    compare(V, F, None, X, W, got, diag)


def test_fandisk_density_and_off_surface_sites(tmp_path, fandisk):
    """Per-vertex density from a PLY property; sites scattered off the surface."""
    V, F = ref.read_off(fandisk)
    rng = np.random.default_rng(5)
    rho = 0.1 + (V[:, 0] - V[:, 0].min()) ** 2 + rng.random(len(V)) * 0.2
    mesh = tmp_path / "fandisk_density.ply"
    ref.write_ply_points(str(mesh), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                     ("z", "double", V[:, 2]), ("density", "float", rho)], faces=F)
    rho32 = rho.astype(np.float32).astype(float)  # what the file holds
    diag = np.linalg.norm(V.max(0) - V.min(0))
    X = surface_points(V, F, 250, rng, offset=0.01 * diag)
    W = rng.uniform(-1, 1, len(X)) * 1e-4 * diag**2
    got, _ = run_cells(tmp_path, mesh, X, W, extra=("--density", "density"))
    compare(V, F, rho32, X, W, got, diag)


def test_open_multi_component_with_empty_cells(tmp_path):
    V, F = open_multi_component_mesh()
    mesh = tmp_path / "open.off"
    write_off(mesh, V, F)
    rng = np.random.default_rng(8)
    X = surface_points(V, F, 120, rng)
    W = np.zeros(len(X))
    # A hidden site (inside a heavy neighbour's cell), a far-away one, and an exact duplicate.
    X = np.vstack([X, X[0] + [0, 0, 1e-3], [50.0, 50.0, 50.0], X[1]])
    W = np.concatenate([W, [-1.0], [0.0], [0.0]])
    W[0] = 0.05
    got, _ = run_cells(tmp_path, str(mesh), X, W)
    want = compare(V, F, None, X, W, got, 3.0, ambiguous=(1, len(X) - 1))
    assert got["mass"][-3] == 0.0 and got["mass"][-2] == 0.0
    assert min(got["mass"][1], got["mass"][-1]) == 0.0  # one copy of the duplicate is empty
    assert (want["mass"] == 0).sum() >= 3


def test_same_bytes_whatever_the_thread_count(tmp_path, elk):
    V, F = ref.read_off(elk)
    rng = np.random.default_rng(3)
    X = surface_points(V, F, 2000, rng)
    W = rng.uniform(-0.2, 0.2, len(X)) * ref.mesh_area(V, F) / len(X)
    _, out1 = run_cells(tmp_path, elk, X, W, extra=("--threads", "1"), tag="t1")
    _, out2 = run_cells(tmp_path, elk, X, W, extra=("--threads", "2"), tag="t2")
    assert out1.read_bytes() == out2.read_bytes()


def test_mesh_formats_agree(tmp_path, elk):
    """The same mesh as .off, .obj and .ply gives the same cells (double precision kept)."""
    V, F = ref.read_off(elk)
    obj = tmp_path / "elk.obj"
    with open(obj, "w") as f:
        for v in V:
            f.write("v %.17g %.17g %.17g\n" % tuple(v))
        for t in F:
            f.write("f %d %d %d\n" % tuple(t + 1))
    ply = tmp_path / "elk.ply"
    ref.write_ply_points(str(ply), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                    ("z", "double", V[:, 2])], faces=F)
    X = surface_points(V, F, 100, np.random.default_rng(1))
    masses = [run_cells(tmp_path, m, X, None, tag=os.path.basename(str(m)))[0]["mass"] for m in (elk, obj, ply)]
    for m in masses[1:]:
        assert np.allclose(m, masses[0], rtol=1e-7, atol=0), "formats disagree"


def one_line_error(p):
    assert p.returncode != 0
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "error:" in lines[0], p.stderr
    return lines[0]


def test_bad_input(tmp_path):
    V, F = open_multi_component_mesh()
    good_mesh = tmp_path / "good.off"
    write_off(good_mesh, V, F)
    sites = tmp_path / "sites.ply"
    ref.write_ply_points(str(sites), [("x", "double", [0.5, 0.2]), ("y", "double", [0.5, 0.2]),
                                      ("z", "double", [0.0, 0.0])])
    out = tmp_path / "out.ply"

    def check(mesh, sites_path, needle, *extra):
        msg = one_line_error(run("cells", mesh, sites_path, "-o", out, *extra))
        assert needle in msg, msg
        assert not out.exists(), "no output may be written on error"

    nan_mesh = tmp_path / "nan.off"
    Vn = V.copy(); Vn[3, 1] = np.nan
    write_off(nan_mesh, Vn, F)
    check(nan_mesh, sites, "non-finite")
    oob = tmp_path / "oob.off"
    write_off(oob, V, np.vstack([F, [[0, 1, len(V) + 5]]]))
    check(oob, sites, "out of range")
    noface = tmp_path / "noface.off"
    write_off(noface, V, np.zeros((0, 3), int))
    check(noface, sites, "no triangles")
    flat = tmp_path / "flat.off"
    write_off(flat, np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]]), np.array([[0, 1, 2]]))
    check(flat, sites, "zero total area")
    dens = tmp_path / "dens.ply"
    for rho, needle in ((np.zeros(len(V)), "zero everywhere"), (-np.ones(len(V)), "negative")):
        ref.write_ply_points(str(dens), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                         ("z", "double", V[:, 2]), ("density", "double", rho)], faces=F)
        check(dens, sites, needle, "--density", "density")
    check(dens, sites, "no vertex property", "--density", "rho")
    check(tmp_path / "missing.off", sites, "cannot open")
    garbage = tmp_path / "garbage.off"
    garbage.write_text("this is not a mesh\n")
    check(garbage, sites, "mesh")
    check(good_mesh, tmp_path / "missing.ply", "cannot open")
    bad_sites = tmp_path / "nan_sites.ply"
    ref.write_ply_points(str(bad_sites), [("x", "double", [0.5, np.nan]), ("y", "double", [0.5, 0.1]),
                                          ("z", "double", [0.0, 0.0])])
    check(good_mesh, bad_sites, "non-finite")
    trunc = tmp_path / "trunc.ply"
    trunc.write_bytes(sites.read_bytes()[:-5])
    check(good_mesh, trunc, "truncated")
    one_line_error(run("cells", good_mesh, sites))  # no -o
    one_line_error(run("cells", good_mesh, sites, "-o", out, "--threads", "x"))
    one_line_error(run("cells", good_mesh, sites, "-o", out, "--bogus"))
    assert run("cells", "--help").returncode == 0
