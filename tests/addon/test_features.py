"""Feature curves in the add-on (features.py, no Blender): the angle's domain is the library's
(capscatter_feature_edges and `capscatter sample --feature-angle`) at every bound, the API's
and the panel's arguments are checked, loose edges are dropped, and the curves are carried over
exactly to the meshes the library derives (vertex copies of capscatter_split_corners, the
refinement of capscatter_exclusion_refine), a split feature vertex being refused.

Uses $CAPSCATTER_BUILD/lib/libcapscatter.so and $CAPSCATTER_BUILD/bin/capscatter."""

import math
import os
import subprocess
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import ROOT

BUILD = os.environ.get("CAPSCATTER_BUILD", os.path.join(ROOT, "build"))
LIB = os.path.join(BUILD, "lib", "libcapscatter.so")
CLI = os.path.join(BUILD, "bin", "capscatter")
os.environ.setdefault("CAPSCATTER_LIBRARY", LIB)

from capacity_scatter import features as F  # noqa: E402
from capacity_scatter import native  # noqa: E402
from capacity_scatter.parameters import ScatterError  # noqa: E402


def box(n=2):
    """The surface of the cube [0, 1]^3, each face an n x n grid of quads split into
    triangles, outward-wound, its vertices welded: (vertices, triangles)."""
    verts, index, tris = [], {}, []

    def vid(p):
        key = tuple(np.round(p, 12))
        if key not in index:
            index[key] = len(verts)
            verts.append(p)
        return index[key]

    for axis in range(3):
        for side in (0.0, 1.0):
            u, v = [a for a in range(3) if a != axis]
            for i in range(n):
                for j in range(n):
                    quad = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        p = np.zeros(3)
                        p[axis], p[u], p[v] = side, (i + di) / n, (j + dj) / n
                        quad.append(vid(p))
                    a, b, c, d = quad
                    flip = (side == 1.0) != (axis == 1)
                    tris += [(a, b, c), (a, c, d)] if flip else [(a, c, b), (a, d, c)]
    return np.array(verts, np.float64), np.array(tris, np.int32)


def cube_edge_pairs(V, E):
    """The pairs of E that lie on one of the cube's 12 edges (two coordinates in {0, 1})."""
    both = np.stack([V[E[:, 0]], V[E[:, 1]]], axis=1)          # k x 2 x 3
    on = ((both == 0.0) | (both == 1.0)).all(axis=1)           # k x 3: coordinate fixed at 0/1
    same = (both[:, 0] == both[:, 1])
    return E[((on & same).sum(axis=1) >= 2)]


@pytest.fixture(scope="module")
def lib():
    assert os.path.exists(LIB), "%s not built (set CAPSCATTER_BUILD)" % LIB
    assert native.load() is not None, native.load_error()
    return native.load()


# ------------------------------------------------------------------------------------------
# The angle's domain: the table, the C ABI, the native CLI
# ------------------------------------------------------------------------------------------

ANGLE_CASES = [(0.0, True), (180.0, True), (math.nextafter(180.0, 0), True),
               (math.nextafter(180.0, math.inf), False), (181.0, False),
               (math.nextafter(0.0, 1), True), (-1e-300, False), (-1.0, False)]


@pytest.mark.parametrize("value,inside", ANGLE_CASES)
def test_angle_domain_is_the_librarys(lib, value, inside):
    try:
        F.FEATURE_ANGLE.check(value)
        accepted = True
    except ScatterError as ex:
        assert "feature_angle must be a number in [0, 180]" in str(ex)
        accepted = False
    assert accepted == inside
    # capscatter_feature_edges: above 180 is a bad argument; below 0 means "none by angle",
    # a value the table (and the CLI, below) never hands it.
    V, T = box()
    mesh = native.Mesh(V, T)
    try:
        if value <= 180.0:
            mesh.feature_edges(value)
        else:
            with pytest.raises(native.NativeError, match=r"feature angle must be in \[0, 180\]"):
                mesh.feature_edges(value)
    finally:
        mesh.close()


@pytest.mark.parametrize("value,inside", ANGLE_CASES)
def test_angle_domain_is_the_native_clis(tmp_path, value, inside):
    assert os.path.exists(CLI), "%s not built (set CAPSCATTER_BUILD)" % CLI
    V, T = box()
    path = tmp_path / "box.off"
    path.write_text("OFF\n%d %d 0\n" % (len(V), len(T)) + "".join("%r %r %r\n" % tuple(v)
                    for v in V.tolist()) + "".join("3 %d %d %d\n" % tuple(t) for t in T))
    proc = subprocess.run([CLI, "sample", str(path), "-n", "40", "--feature-angle", repr(value),
                           "--tolerance", "1e-3", "-o", str(tmp_path / "out.ply")],
                          capture_output=True, text=True, timeout=300)
    rejected = proc.returncode != 0 and "must be in [0, 180]" in proc.stderr
    assert rejected != inside, (value, proc.returncode, proc.stderr)
    if inside:
        assert proc.returncode == 0, proc.stderr


# ------------------------------------------------------------------------------------------
# Arguments
# ------------------------------------------------------------------------------------------

def test_feature_spec_arguments():
    assert F.feature_spec() is None
    s = F.feature_spec(sharp=True, angle=30, boundary=True)
    assert (s.sharp, s.angle, s.boundary) == (True, 30.0, True)
    assert isinstance(s.angle, float)
    assert F.feature_spec(angle=np.float32(45.0)).angle == 45.0
    assert "marked sharp or sharper than 30 degrees" in s.words()
    with pytest.raises(ScatterError, match=r"feature_angle must be a number in \[0, 180\] "
                                           r"\(got 200\)"):
        F.feature_spec(angle=200)
    with pytest.raises(ScatterError, match="feature_angle must be a number, not 'steep'"):
        F.feature_spec(angle="steep")
    with pytest.raises(ScatterError, match="feature_angle must be finite"):
        F.feature_spec(angle=float("nan"))
    with pytest.raises(ScatterError, match="feature_sharp must be True or False, not 1"):
        F.feature_spec(sharp=1)
    with pytest.raises(ScatterError, match="feature_boundary must be True or False"):
        F.feature_spec(boundary="yes")


def _settings(**kw):
    d = dict(use_features=True, feature_sharp=True, feature_by_angle=False, feature_angle=30.0,
             feature_boundary=False)
    d.update(kw)
    return SimpleNamespace(**d)


def test_panel_settings():
    assert F.spec_from_settings(_settings(use_features=False)) is None
    assert F.settings_signature(_settings(use_features=False)) is None
    s = F.spec_from_settings(_settings(feature_by_angle=True, feature_angle=40.0))
    assert (s.sharp, s.angle, s.boundary) == (True, 40.0, False)
    assert F.spec_from_settings(_settings(feature_angle=40.0)).angle is None  # By Angle off
    with pytest.raises(ScatterError, match="Keep on Features is on but no source is chosen"):
        F.spec_from_settings(_settings(feature_sharp=False))
    assert F.settings_signature(_settings()) != F.settings_signature(
        _settings(feature_boundary=True))
    # The angle counts only when By Angle is on.
    assert F.settings_signature(_settings(feature_angle=40.0)) == F.settings_signature(
        _settings(feature_angle=50.0))


# ------------------------------------------------------------------------------------------
# Edges
# ------------------------------------------------------------------------------------------

def test_face_edges_drop_loose_edges_and_duplicates():
    T = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    pairs = np.array([[1, 0], [0, 1], [2, 0], [3, 4], [1, 3]])   # 3-4, 1-3: not sides
    assert F.face_edges(pairs, T, 5).tolist() == [[0, 1], [0, 2]]
    assert F.face_edges(np.zeros((0, 2)), T, 5).shape == (0, 2)


def test_derived_edges_of_a_split_are_the_same_pairs():
    """capscatter_split_corners keeps each triangle's order and corners: with identity parents
    and no copies the pairs come back as they were, and a side of no feature edge is none."""
    T = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    out = F.derived_edges([[2, 0], [1, 2]], T, T, *F.identity_parents(2))
    assert out.tolist() == [[0, 2], [1, 2]]


def test_derived_edges_follow_a_refinement():
    """A triangle (0, 1, 2) cut at the midpoint 3 of its side (0, 1): the feature edge (0, 1)
    becomes (0, 3) and (1, 3); the cut (2, 3) is not on it."""
    parent = np.array([[0, 1, 2]])
    child = np.array([[0, 3, 2], [3, 1, 2]])
    uv = np.array([[[0, 0], [0.5, 0], [0, 1]], [[0.5, 0], [1, 0], [0, 1]]], np.float64)
    out = F.derived_edges([[1, 0]], parent, child, [0, 0], uv)
    assert out.tolist() == [[0, 3], [1, 3]]
    assert F.derived_edges([[1, 2]], parent, child, [0, 0], uv).tolist() == [[1, 2]]


def test_coincident_feature_vertices_are_found():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0.0]])
    assert F.coincident_vertex(V, [[0, 1], [0, 2]]) is None
    assert F.coincident_vertex(V, [[0, 1], [2, 3]]) == 1
    with pytest.raises(ScatterError, match="split into coincident copies.*because"):
        F.check_unsplit(V, [[0, 1], [2, 3]], "Box", "because")


# ------------------------------------------------------------------------------------------
# The library's derived meshes
# ------------------------------------------------------------------------------------------

def test_angle_finds_the_cube_edges(lib):
    V, T = box(3)
    mesh = native.Mesh(V, T)
    try:
        E = mesh.feature_edges(30.0)
        assert len(E) == 12 * 3 and len(cube_edge_pairs(V, E)) == len(E)
        assert len(mesh.feature_edges(None)) == 0
        assert len(mesh.feature_edges(None, boundary=True)) == 0     # closed
    finally:
        mesh.close()


def test_split_corners_copies_are_refused_and_unsplit_ones_kept(lib):
    """A per-corner value that differs between the faces at the cube's edges (one value per
    face: the slope mask's case) gives those vertices copies: the curves cannot be carried
    over. A per-corner value that is one per vertex makes no copy: the same pairs."""
    V, T = box(2)
    mesh = native.Mesh(V, T)
    try:
        E = mesh.feature_edges(30.0)
        per_face = np.repeat(np.arange(len(T), dtype=np.float64)[:, None] // 8 + 1, 3, axis=1)
        v2, t2, _d, face, uv = mesh.split_corners(per_face, parents=True)
        assert len(v2) > len(V) and face.tolist() == list(range(len(T)))
        out = F.derived_edges(E, T, t2, face, uv)
        assert len(out) == 2 * len(E)          # both sides' copies
        with pytest.raises(ScatterError, match="coincident copies"):
            F.check_unsplit(v2, out, "Box", "its density differs there")
        per_vertex = (V[:, 0] + 2.0)[T]
        v3, t3, _d = mesh.split_corners(per_vertex)
        assert len(v3) == len(V)
        kept = F.derived_edges(E, T, t3, *F.identity_parents(len(t3)))
        assert kept.tolist() == E.tolist()
        F.check_unsplit(v3, kept, "Box", "")
    finally:
        mesh.close()


def test_exclusion_refinement_carries_the_curves_exactly(lib):
    """The cube refined near a zone (a point at a corner): the curves carried over are the
    refined mesh's own edges by angle, every piece on a cube edge."""
    V, T = box(2)
    mesh = native.Mesh(V, T)
    zone = native.Zone(np.array([[0.0, 0.0, 0.0]]))
    try:
        E = mesh.feature_edges(30.0)
        v2, t2, _d, face, uv = mesh.exclude(zone, 0.2, 0.05, parents=True)
        assert len(t2) > 4 * len(T)
        out = F.derived_edges(E, T, t2, face, uv)
        refined = native.Mesh(v2, t2)
        try:
            by_angle = refined.feature_edges(30.0)
        finally:
            refined.close()
        assert len(out) > len(E)
        assert out.tolist() == by_angle.tolist()
        assert len(cube_edge_pairs(v2, out)) == len(out)
        F.check_unsplit(v2, out, "Box", "")
    finally:
        zone.close()
        mesh.close()


def test_sampling_with_features_keeps_samples_on_the_cube_edges(lib):
    """native.sample with feature_edges (capscatter_sample_features): the 8 corners hold a
    sample, the samples near the edges lie on them (up to rounding), counts are exact."""
    V, T = box(3)
    mesh = native.Mesh(V, T)
    try:
        E = mesh.feature_edges(30.0)
        r = native.sample(mesh, [60, 20], [1.0, 2.0], seed=3, tolerance=1e-4,
                          feature_edges=E)
    finally:
        mesh.close()
    assert np.bincount(r.groups).tolist() == [60, 20]
    X = r.positions
    fixed = ((X <= 1e-12) | (X >= 1 - 1e-12)).sum(axis=1)
    corners = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)], float)
    assert all(np.linalg.norm(X - c, axis=1).min() <= 1e-12 for c in corners)
    d_edge = np.sort(np.minimum(X, 1 - X), axis=1)[:, 1]    # distance to the nearest edge line
    spacing = math.sqrt(2 * 6.0 / (math.sqrt(3) * len(X)))
    near = d_edge < 0.3 * spacing
    assert near.sum() > 8 and (d_edge[near] <= 1e-12).all(), d_edge[near].max()
    assert (fixed[near] >= 2).all()
