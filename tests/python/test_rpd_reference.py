"""Self-tests of the independent reference RPD (tests/python/rpd_reference.py) against analytic
answers, so that it can in turn judge the C++ engine."""

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rpd_reference as ref  # noqa: E402

# Unit square [0,1]^2 at z = 0, split along the diagonal (0,0)-(1,1).
SQ_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
SQ_F = np.array([[0, 1, 2], [0, 2, 3]])


def grid_mesh(nx, ny, jitter=0.0, seed=0, z=None):
    """Triangulated [0,1]^2 grid; optional interior jitter and height function z(x, y)."""
    rng = np.random.default_rng(seed)
    xs, ys = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1), indexing="ij")
    V = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    inner = (V[:, 0] > 0) & (V[:, 0] < 1) & (V[:, 1] > 0) & (V[:, 1] < 1)
    V[inner, :2] += jitter * rng.uniform(-1, 1, (inner.sum(), 2)) / max(nx, ny)
    if z is not None:
        V[:, 2] = z(V[:, 0], V[:, 1])
    idx = lambda i, j: i * (ny + 1) + j  # noqa: E731
    F = []
    for i in range(nx):
        for j in range(ny):
            F.append((idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)))
            F.append((idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)))
    return V, np.array(F)


def test_two_sites_uniform():
    r = ref.reference_rpd(SQ_V, SQ_F, None, [[0.25, 0.5, 0], [0.75, 0.5, 0]])
    np.testing.assert_allclose(r["mass"], [0.5, 0.5], rtol=1e-14)
    np.testing.assert_allclose(r["centroid"], [[0.25, 0.5, 0], [0.75, 0.5, 0]], atol=1e-14)
    assert list(r["valence"]) == [1, 1]
    assert r["pairs"].tolist() == [[0, 1]]
    np.testing.assert_allclose(r["boundary_length"], [1.0], rtol=1e-14)
    # Theorem 6: c_01 = (int of rho on the bisector) / (2 |x1 - x0|) = 1 / (2 * 0.5)
    np.testing.assert_allclose(r["coupling"], [1.0], rtol=1e-14)
    # energy of cell 0: int over [0,.5]x[0,1] of (x-.25)^2 + (y-.5)^2
    e0 = 0.5 * (1 / 12) + (0.5 ** 3 / 12) * 1.0
    np.testing.assert_allclose(r["energy"], [e0, e0], rtol=1e-13)


def test_two_sites_weighted_linear_density():
    # density rho = 1 + x; bisector at s = (x0 + x1)/2 + (w0 - w1) / (2 (x1 - x0))
    rho = 1.0 + SQ_V[:, 0]
    x0, x1, w0, w1 = 0.2, 0.7, 0.03, -0.01
    s = 0.5 * (x0 + x1) + (w0 - w1) / (2 * (x1 - x0))
    r = ref.reference_rpd(SQ_V, SQ_F, rho, [[x0, 0.3, 0], [x1, 0.9, 0]], [w0, w1])
    # the sites differ in y too: the bisector is then not vertical; redo with equal y
    r = ref.reference_rpd(SQ_V, SQ_F, rho, [[x0, 0.3, 0], [x1, 0.3, 0]], [w0, w1])
    m0 = s + s * s / 2
    m1 = 1.5 - m0
    np.testing.assert_allclose(r["mass"], [m0, m1], rtol=1e-13)
    mx0 = s ** 2 / 2 + s ** 3 / 3  # int x (1+x) over [0,s]
    my0 = 0.5 * m0                 # symmetric in y
    np.testing.assert_allclose(r["moment"][0], [mx0, my0, 0], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(r["coupling"], [(1 + s) / (2 * (x1 - x0))], rtol=1e-13)
    assert abs(r["mass"].sum() - ref.mesh_mass(SQ_V, SQ_F, rho)) < 1e-14


def test_offsurface_site_equals_weight():
    # |p - x|^2 with x at height h is the planar distance + h^2: same as weight -h^2.
    a = ref.reference_rpd(SQ_V, SQ_F, None, [[0.3, 0.4, 0.2], [0.6, 0.7, -0.1], [0.8, 0.2, 0]])
    b = ref.reference_rpd(SQ_V, SQ_F, None, [[0.3, 0.4, 0], [0.6, 0.7, 0], [0.8, 0.2, 0]],
                          [-0.04, -0.01, 0])
    np.testing.assert_allclose(a["mass"], b["mass"], rtol=1e-13)
    assert a["valence"].tolist() == b["valence"].tolist() == [2, 2, 2]


def test_hidden_and_outside_sites():
    r = ref.reference_rpd(SQ_V, SQ_F, None, [[0.5, 0.5, 0], [0.4, 0.5, 0], [5, 5, 5]], [0, -10, 0])
    assert r["mass"][1] == 0 and r["mass"][2] == 0
    assert r["valence"].tolist() == [0, 0, 0]
    np.testing.assert_allclose(r["mass"][0], 1.0, rtol=1e-14)
    np.testing.assert_allclose(r["centroid"][1], [0.4, 0.5, 0])


def test_bisector_on_triangle_edge_counts_once():
    # the bisector of these sites is the square's diagonal, i.e. the shared triangle edge
    r = ref.reference_rpd(SQ_V, SQ_F, None, [[0.25, 0.75, 0], [0.75, 0.25, 0]])
    np.testing.assert_allclose(r["mass"], [0.5, 0.5], rtol=1e-14)
    assert r["valence"].tolist() == [1, 1]
    np.testing.assert_allclose(r["boundary_length"], [math.sqrt(2)], rtol=1e-13)


def test_square_lattice_point_contacts_do_not_count():
    pts = [[(i + 0.5) / 3, (j + 0.5) / 3, 0] for i in range(3) for j in range(3)]
    V, F = grid_mesh(5, 7, jitter=0.3, seed=1)
    r = ref.reference_rpd(V, F, None, pts)
    np.testing.assert_allclose(r["mass"], 1 / 9, rtol=1e-12)
    # corners 2, edge middles 3, centre 4 (diagonal cells touch only at a point)
    assert r["valence"].reshape(3, 3).tolist() == [[2, 3, 2], [3, 4, 3], [2, 3, 2]]


def test_against_pixel_voronoi():
    rng = np.random.default_rng(3)
    X = np.c_[rng.uniform(0, 1, (30, 2)), np.zeros(30)]
    V, F = grid_mesh(6, 6, jitter=0.4, seed=2)
    r = ref.reference_rpd(V, F, None, X)
    g = (np.arange(800) + 0.5) / 800
    px, py = np.meshgrid(g, g, indexing="ij")
    P = np.stack([px.ravel(), py.ravel()], axis=1)
    own = ((P[:, None, :] - X[None, :, :2]) ** 2).sum(axis=2).argmin(axis=1)
    est = np.bincount(own, minlength=30) / len(P)
    np.testing.assert_allclose(r["mass"], est, atol=3e-4)
    assert abs(r["mass"].sum() - 1.0) < 1e-13


def test_hessian_matches_finite_differences_on_curved_mesh():
    V, F = grid_mesh(8, 8, jitter=0.3, seed=4, z=lambda x, y: 0.3 * np.sin(3 * x) * np.cos(2 * y))
    rho = 0.5 + V[:, 0] + 0.3 * V[:, 1]
    rng = np.random.default_rng(5)
    X = np.c_[rng.uniform(0, 1, (12, 2)), rng.uniform(-0.1, 0.3, 12)]
    W = rng.uniform(-0.01, 0.01, 12)
    r = ref.reference_rpd(V, F, rho, X, W)
    h = 1e-6
    C = np.zeros((12, 12))
    for (i, j), c in zip(r["pairs"], r["coupling"]):
        C[i, j] = C[j, i] = c
    for j in range(12):
        Wp, Wm = W.copy(), W.copy()
        Wp[j] += h
        Wm[j] -= h
        dm = (ref.reference_rpd(V, F, rho, X, Wp)["mass"] - ref.reference_rpd(V, F, rho, X, Wm)["mass"]) / (2 * h)
        expect = -C[:, j]
        expect[j] = C[j].sum()
        np.testing.assert_allclose(dm, expect, atol=2e-6 * max(1.0, np.abs(expect).max()))


def test_energy_gradient_theorem5():
    # d/dx_i of sum_k int rho |p - x_k|^2 over cell k equals 2 m_i (x_i - b_i)
    V, F = grid_mesh(6, 6, jitter=0.2, seed=6)
    rho = 1.0 + V[:, 1] ** 2
    rng = np.random.default_rng(7)
    X = np.c_[rng.uniform(0.1, 0.9, (8, 2)), np.zeros(8)]
    W = rng.uniform(-0.005, 0.005, 8)
    r = ref.reference_rpd(V, F, rho, X, W)
    E = lambda Y: ref.reference_rpd(V, F, rho, Y, W)["energy"].sum() - (W * ref.reference_rpd(V, F, rho, Y, W)["mass"]).sum()  # noqa: E731
    h = 1e-6
    for i in (0, 3):
        for d in (0, 1):
            Xp, Xm = X.copy(), X.copy()
            Xp[i, d] += h
            Xm[i, d] -= h
            fd = (E(Xp) - E(Xm)) / (2 * h)
            an = 2 * r["mass"][i] * (X[i, d] - r["centroid"][i, d])
            assert abs(fd - an) < 1e-6


def test_io_roundtrip(tmp_path):
    cols = [("x", "double", [0.1, 0.2]), ("y", "double", [1.5, -2]), ("z", "float", [0.25, 3]),
            ("weight", "double", [1e-3, -2e-3]), ("group", "int", [0, 7])]
    for binary in (True, False):
        p = tmp_path / f"p{int(binary)}.ply"
        ref.write_ply_points(str(p), cols, binary=binary)
        d = ref.read_ply_points(str(p))
        for name, _, vals in cols:
            np.testing.assert_allclose(d[name], vals, rtol=1e-7)
    off = tmp_path / "m.off"
    off.write_text("OFF\n# comment\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n9 9 9\n4 0 1 2 3\n3 0 2 4\n")
    V, F = ref.read_off(str(off))
    assert V.shape == (5, 3) and F.tolist() == [[0, 1, 2], [0, 2, 3], [0, 2, 4]]
    mp = tmp_path / "m.ply"
    ref.write_ply_points(str(mp), [("x", "float", V[:, 0]), ("y", "float", V[:, 1]),
                                   ("z", "float", V[:, 2]), ("density", "float", [1, 2, 3, 4, 5])],
                         faces=F)
    V2, F2, rho = ref.read_mesh(str(mp), "density")
    assert F2.tolist() == F.tolist() and rho.tolist() == [1, 2, 3, 4, 5]
    xyz = tmp_path / "p.xyz"
    xyz.write_text("# pts\n1 2 3\n4 5 6 7\n\n")
    assert ref.read_xyz(str(xyz)).tolist() == [[1, 2, 3], [4, 5, 6]]
