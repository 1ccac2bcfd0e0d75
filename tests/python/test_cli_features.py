"""Feature-preserving sampling through the CLI (--feature-angle, --feature-edges,
--feature-boundary; paper section 5): flag and file errors, the acceptance criteria on fandisk
at 5000 samples with features at 60 degrees (feature_criteria.py), and on meshes the sampler was
not tuned on (CGAL's joint and anchor, the generated CAD part): every cell within the tolerance,
no empty cell, the same bytes for 1 and 2 threads, for feature and adaptive runs."""

import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import feature_criteria as fc  # noqa: E402
import rpd_reference as ref  # noqa: E402
from cad_model import cad_part  # noqa: E402
from cli_common import cgal_mesh, load_library, run, write_off  # noqa: E402


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    d = tmp_path_factory.mktemp("meshes")
    out = {name: cgal_mesh(d, name + ".off") for name in ("fandisk", "joint", "anchor", "couplingdown", "b9_mesh", "pinion",
                                                            "cheese")}
    out["cad"] = str(d / "cad.off")
    write_off(out["cad"], *cad_part())
    return out


def uniform_spacing(V, F, n):
    return np.full(n, np.sqrt(2 * ref.mesh_area(V, F) / (np.sqrt(3) * n)))


def off_to_on_curve(V, E, X, h):
    """The smallest distance, in spacings h, from a sample off the curves to one on them."""
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    d, _, _ = fc.segment_distances(X, V[E[:, 0]], V[E[:, 1]])
    on = d <= fc.ON_CURVE * diag
    P, Q = X[on], X[~on]
    return min(float(np.linalg.norm(Q[s:s + 256, None] - P[None], axis=2).min())
               for s in range(0, len(Q), 256)) / h


def test_flag_and_file_errors(tmp_path, meshes):
    mesh = meshes["joint"]
    out = tmp_path / "o.ply"
    r = run("sample", mesh, "-n", 100, "--feature-angle", 200, "-o", out)
    assert r.returncode != 0 and "--feature-angle must be in [0, 180]" in r.stderr
    bad = tmp_path / "edges.txt"
    bad.write_text("# a comment\n0 1\n2 x\n")
    r = run("sample", mesh, "-n", 100, "--feature-edges", bad, "-o", out)
    assert r.returncode != 0 and "line 3" in r.stderr and str(bad) in r.stderr, r.stderr
    bad.write_text("0 1 2\n")
    r = run("sample", mesh, "-n", 100, "--feature-edges", bad, "-o", out)
    assert r.returncode != 0 and "more than two" in r.stderr
    V, F = ref.read_off(mesh)
    bad.write_text(f"{F[0][0]} {F[0][1]}\n{F[0][0]} {F[0][0]}\n")
    r = run("sample", mesh, "-n", 100, "--feature-edges", bad, "-o", out)
    assert r.returncode != 0 and "feature edge 1" in r.stderr and "itself" in r.stderr, r.stderr
    bad.write_text(f"0 {len(V)}\n")
    r = run("sample", mesh, "-n", 100, "--feature-edges", bad, "-o", out)
    assert r.returncode != 0 and "outside" in r.stderr, r.stderr
    assert not out.exists()


def test_edge_file_and_angle_are_the_same_curves(tmp_path, lib, meshes):
    """--feature-edges with the pairs capscatter_feature_edges finds gives the --feature-angle bytes."""
    mesh = meshes["cad"]
    V, F = ref.read_off(mesh)
    E = fc.feature_edges(lib, V, F, 40)
    edges = tmp_path / "edges.txt"
    edges.write_text("".join(f"{b} {a}\n" for a, b in E[::-1]))  # any order, either direction
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    run("sample", mesh, "-n", 600, "--feature-angle", 40, "-o", a, check=True)
    run("sample", mesh, "-n", 600, "--feature-edges", edges, "-o", b, check=True)
    assert a.read_bytes() == b.read_bytes()


@pytest.fixture(scope="module")
def lib():
    return load_library()


def assert_feature_criteria(tmp_path, lib, mesh, angle, *extra):
    """`capscatter sample MESH -n 5000 --feature-angle ANGLE` meets the feature criteria: every
    cell within the tolerance and none empty; the samples on the curves lie on them; none off
    them within 0.3 spacings of a curve, nor within 0.6 spacings of a curve's sample; every gap
    along the curves, corners included, within [0.6, 1.6] spacings."""
    out, stats = tmp_path / "s.ply", tmp_path / "s.json"
    run("sample", mesh, "-n", 5000, "--feature-angle", angle, *extra, "-o", out, "--stats", stats, check=True)
    V, F = ref.read_off(mesh)
    s = ref.read_ply_points(out)
    X = np.stack([s["x"], s["y"], s["z"]], 1)
    E = fc.feature_edges(lib, V, F, angle)
    h = uniform_spacing(V, F, len(X))
    m = fc.measure(V, F, E, X, h)
    st = json.loads(stats.read_text())
    assert st["max_rel_capacity_error"] <= 1e-4 and st["empty_cells"] == 0, st
    assert m["on_curve_samples"] == st["feature_samples"], m
    assert m["max_curve_distance"] <= 1e-15, m           # on the curves up to rounding
    assert m["crowding_samples"] == 0, m                  # none off the curves within 0.3 spacings
    assert m["gaps_outside"] == 0, m
    # The separation holds across the curves too (sampler.cpp, separate_from_curves).
    assert off_to_on_curve(V, E, X, h[0]) >= 0.6


def test_fandisk_feature_criteria_at_5000(tmp_path, lib, meshes):
    assert_feature_criteria(tmp_path, lib, meshes["fandisk"], 60)


def test_cad_part_feature_criteria_at_5000(tmp_path, lib, meshes):
    """The generated CAD part at 5000 samples, features at 40 degrees (the chamfer's edges too):
    the same criteria as fandisk's, on straight edges between corners and on the boss's loops."""
    assert_feature_criteria(tmp_path, lib, meshes["cad"], 40, "--seed", 0)


@pytest.mark.parametrize("name,angle,n,extra", [
    ("joint", 60, 1500, []),
    ("cad", 40, 1500, ["--density", "lfs"]),
    ("anchor", -1, 1500, ["--density", "lfs"]),
])
def test_unseen_meshes_exact_nonempty_deterministic(tmp_path, lib, meshes, name, angle, n, extra):
    mesh = meshes[name]
    features = ["--feature-angle", angle] if angle >= 0 else []
    a, b = tmp_path / "t1.ply", tmp_path / "t2.ply"
    for out, threads in ((a, 1), (b, 2)):
        run("sample", mesh, "-n", n, *features, *extra, "--threads", threads, "-o", out, check=True)
    assert a.read_bytes() == b.read_bytes()
    r = run("metrics", mesh, a, *extra, "--json")
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    assert m["empty_cells"] == 0 and m["max_rel_capacity_error"] <= 1e-4, m
    if features:
        V, F = ref.read_off(mesh)
        s = ref.read_ply_points(a)
        X = np.stack([s["x"], s["y"], s["z"]], 1)
        c = fc.measure(V, F, fc.feature_edges(lib, V, F, angle), X, uniform_spacing(V, F, len(X)))
        assert c["max_curve_distance"] <= 1e-15 and c["on_curve_samples"] > 0, c


@pytest.mark.parametrize("name,n,seed", [("joint", 2000, 1), ("joint", 2000, 4), ("joint", 2000, 7),
                                         ("joint", 3000, 1), ("joint", 3000, 4),
                                         ("pinion", 3000, 1), ("pinion", 3000, 3)])
def test_corners_converge(tmp_path, lib, meshes, name, n, seed):
    """CGAL's joint at 2000 and 3000 samples, features at 60 degrees: at its box-like corners a
    curve leaves a face along the face's normal, where the masses jump (weight_solver.cpp,
    kink_pair); seeds whose final solve meets such a jump (2000: 1 and 7, repaired by the corner
    clearance and the repair steps; 3000: 1, whose solve must keep the pair at the jump; 2000 and
    3000: 4, a corner at a reflex vertex, converging after the feature repairs since the curves'
    samples are spread evenly and the samples beside them separated from them), and CGAL's
    pinion at 3000, seeds 1 and 3 (at a tooth's tip the axial edge leaves the gear's face along
    its normal; NOT_CONVERGED before the repairs grew the corner clearance) must end
    with every cell within the tolerance, no empty cell, the curves' samples on them and none but
    a corner's within 0.6 spacings of a corner along its curve."""
    mesh = meshes[name]
    out = tmp_path / "j.ply"
    run("sample", mesh, "-n", n, "--feature-angle", 60, "--seed", seed, "-o", out, check=True)
    r = run("metrics", mesh, out, "--json")
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    assert m["empty_cells"] == 0 and m["max_rel_capacity_error"] <= 1e-4, m
    V, F = ref.read_off(mesh)
    s = ref.read_ply_points(out)
    X = np.stack([s["x"], s["y"], s["z"]], 1)
    E = fc.feature_edges(lib, V, F, 60)
    c = fc.measure(V, F, E, X, uniform_spacing(V, F, len(X)))
    assert c["max_curve_distance"] <= 1e-15 and c["on_curve_samples"] > 0, c
    assert not [g for g in c["outside"] if g[3] and g[0] < 0.6], c  # no short gap at a corner


def sample_on_1_and_2_threads(tmp_path, mesh, n, seed, *extra):
    """Samples `mesh` (features at 60 degrees) with 1 and 2 threads; checks the same bytes, every
    cell within the tolerance and no empty cell; returns the 1-thread PLY's path."""
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    for out, threads in ((a, 1), (b, 2)):
        run("sample", mesh, "-n", n, "--feature-angle", 60, "--seed", seed, "--threads", threads,
            "-o", out, *extra, check=True)
    assert a.read_bytes() == b.read_bytes()
    r = run("metrics", mesh, a, "--json")
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    assert m["empty_cells"] == 0 and m["max_rel_capacity_error"] <= 1e-4, m
    return a


@pytest.mark.parametrize("name,n,seed", [("couplingdown", 1000, 0), ("couplingdown", 1000, 1),
                                         ("couplingdown", 1000, 2), ("couplingdown", 1000, 3),
                                         ("b9_mesh", 1000, 0)])
def test_close_corners_share_a_sample(tmp_path, lib, meshes, name, n, seed):
    """Corners closer than kCornerMerge (1) local spacing share one sample (feature_constraint.h):
    CGAL's couplingdown at 1000 samples has two pairs of corners half a spacing apart (short
    steps at 60 degrees; each pair pinned apart, every seed ended NOT_CONVERGED), b9_mesh 2103
    corners, more than the samples (refused). Now: every cell within the tolerance, no empty
    cell, the same bytes for 1 and 2 threads, fewer corners holding a sample than the graph has,
    and every corner within a spacing of a sample sitting on a corner."""
    mesh = meshes[name]
    st = tmp_path / "a.json"
    a = sample_on_1_and_2_threads(tmp_path, mesh, n, seed, "--stats", st)
    V, F = ref.read_off(mesh)
    E = fc.feature_edges(lib, V, F, 60)
    corners = np.array(sorted(fc.corners(V, E)[0]))
    stats = json.loads(st.read_text())
    assert 0 < stats["feature_corners"] < len(corners), stats
    s = ref.read_ply_points(a)
    X = np.stack([s["x"], s["y"], s["z"]], 1)
    d = np.linalg.norm(X[:, None, :] - V[corners][None], axis=2)
    at_corner = d.min(1) == 0
    assert at_corner.sum() >= stats["feature_corners"]
    assert d[at_corner].min(0).max() < uniform_spacing(V, F, n)[0], d[at_corner].min(0).max()


@pytest.mark.parametrize("seed", [1, 2])
def test_short_curves_carry_no_sample(tmp_path, lib, meshes, seed):
    """A curve between two junctions whose samples are fewer than kShortCurve (1.6) local
    spacings apart carries no sample of its own (feature_constraint.h). CGAL's cheese at 3000
    samples, features at 60 degrees: 550 of its curves are 1.48 spacings long, and seeds 1 and 2
    ended NOT_CONVERGED while their samples crowded onto them. Now: every cell within the
    tolerance, no empty cell, the same bytes for 1 and 2 threads, and almost no sample inside a
    curve under 1.5 spacings whose two ends are junctions holding samples (seed 1 has one sample
    on one of its 519 such curves, seed 2 none; a sample the constraint did not place can still
    land on an edge, since the surface point closest to a point beside a convex edge is on it)."""
    mesh = meshes["cheese"]
    a = sample_on_1_and_2_threads(tmp_path, mesh, 3000, seed)
    V, F = ref.read_off(mesh)
    E = fc.feature_edges(lib, V, F, 60)
    s = ref.read_ply_points(a)
    X = np.stack([s["x"], s["y"], s["z"]], 1)
    h = uniform_spacing(V, F, len(X))[0]
    held = {tuple(p) for p in X}
    degree = np.bincount(E.ravel(), minlength=len(V))
    inside, short = 0, 0
    for chain in fc.curves(V, E):
        length = float(np.linalg.norm(np.diff(V[chain], axis=0), axis=1).sum())
        if chain[0] == chain[-1] or length >= 1.5 * h or min(degree[chain[0]], degree[chain[-1]]) < 3:
            continue
        if tuple(V[chain[0]]) not in held or tuple(V[chain[-1]]) not in held:
            continue
        short += 1
        d, _, par = fc.segment_distances(X, V[chain[:-1]], V[chain[1:]])
        ends = np.minimum(np.linalg.norm(X - V[chain[0]], axis=1), np.linalg.norm(X - V[chain[-1]], axis=1))
        inside += int(((d <= 1e-12 * h) & (ends > 1e-12 * h)).sum())
    assert short > 300 and inside <= short // 100, (short, inside)
