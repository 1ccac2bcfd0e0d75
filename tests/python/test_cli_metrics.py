"""`capscatter metrics` (the C++ library through its C ABI) against the independent reference
evaluator rpd_reference.py, on point sets it has not seen: random sites on a real mesh (CGAL's
elk, 3290 triangles) and on a generated open surface, with and without weights, targets and a
per-vertex density, from our PLY and from plain `x y z` text.

The CLI is $CAPSCATTER_BUILD/bin/capscatter (see cli_common.py)."""

import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cli_common  # noqa: E402
import rpd_reference as ref  # noqa: E402
from cli_common import surface_points  # noqa: E402


def run(*args, check=True):
    return cli_common.run(*args, check=check)


@pytest.fixture(scope="module")
def elk(tmp_path_factory):
    path = cli_common.cgal_mesh(tmp_path_factory.mktemp("cgal"), "elk.off")
    V, F = ref.read_off(path)
    return path, V, F


def compare(cli_json, cells_ply, r, n):
    """The CLI's JSON + per-cell PLY against reference_metrics output r."""
    assert cli_json["n"] == n
    assert cli_json["empty_cells"] == r["empty_cells"]
    c = ref.read_ply_points(cells_ply)
    ref_mass = r["rpd"]["mass"]
    scale = ref_mass.max()
    np.testing.assert_allclose(c["mass"], ref_mass, rtol=1e-9, atol=1e-12 * scale,
                               err_msg="per-cell masses differ from the exact reference (about 1e-7 "
                               "relative means the CLI read the mesh coordinates as float32)")
    for key in ("max_rel_capacity_error", "rms_rel_capacity_error", "capacity_variance"):
        assert abs(cli_json[key] - r[key]) <= 1e-9 * max(r[key], 1e-3), key
    nonempty = ref_mass > 0
    assert (c["valence"][nonempty] == r["rpd"]["valence"][nonempty]).all()
    assert cli_json["valence_histogram"] == r["valence_histogram"]
    assert cli_json["valence_percent"].keys() == r["valence_percent"].keys()
    for k, v in r["valence_percent"].items():
        assert abs(cli_json["valence_percent"][k] - v) < 1e-9
    assert abs(cli_json["delta_min"] - r["delta_min"]) <= 1e-9 * r["delta_min"]
    assert abs(cli_json["delta_avg"] - r["delta_avg"]) <= 1e-9 * r["delta_avg"]


@pytest.mark.parametrize("fmt", ["off", "ply"])
def test_cli_reads_meshes_in_double_precision(tmp_path, fmt):
    """Coordinates such as 0.1 are not float32 numbers: a reader that rounds them to float
    (OpenMesh's readers do) shifts every mass by ~1e-8 relative and breaks the 1e-9 agreement."""
    V = np.array([[0.1, 0.3, 0.7], [1.3, 0.3, 0.7], [1.3, 1.1, 0.7], [0.1, 1.1, 0.7]]) / 3.0
    F = np.array([[0, 1, 2], [0, 2, 3]])
    X = np.array([[0.1, 0.2, 0.7 / 3], [0.35, 0.3, 0.7 / 3]])
    mesh = tmp_path / f"m.{fmt}"
    if fmt == "off":
        with open(mesh, "w") as f:
            f.write("OFF\n4 2 0\n")
            np.savetxt(f, V, fmt="%.17g")
            f.write("3 0 1 2\n3 0 2 3\n")
    else:
        ref.write_ply_points(str(mesh), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                         ("z", "double", V[:, 2])], faces=F)
    xyz = tmp_path / "p.xyz"
    np.savetxt(xyz, X, fmt="%.17g")
    run("metrics", mesh, xyz, "--json", "--cells", tmp_path / "c.ply")
    want = ref.reference_rpd(V, F, None, X)["mass"]
    got = ref.read_ply_points(str(tmp_path / "c.ply"))["mass"]
    assert np.abs(got - want).max() <= 1e-12 * want.max(), (
        f"{fmt} mesh read with rounded coordinates: masses {got} vs exact {want}")


def test_random_xyz_on_real_mesh(elk, tmp_path):
    path, V, F = elk
    rng = np.random.default_rng(2024)
    X = surface_points(V, F, 300, rng)
    xyz = tmp_path / "pts.xyz"
    np.savetxt(xyz, X, fmt="%.17g", header="points from another tool")
    out = run("metrics", path, xyz, "--json", "--cells", tmp_path / "cells.ply")
    r = ref.reference_metrics(V, F, None, X)
    compare(json.loads(out.stdout), str(tmp_path / "cells.ply"), r, 300)
    assert json.loads(out.stdout)["weighted"] is False


def test_weighted_ply_with_targets_and_density(elk, tmp_path):
    _, V, F = elk
    c = V.mean(axis=0)
    ext = np.ptp(V, axis=0).max()
    rho = 0.2 + np.exp(-(((V - c) / ext) ** 2).sum(axis=1) * 8)  # smooth painted density
    mesh = tmp_path / "elk_density.ply"
    ref.write_ply_points(str(mesh), [("x", "double", V[:, 0]), ("y", "double", V[:, 1]),
                                     ("z", "double", V[:, 2]), ("density", "float", rho.astype(np.float32))],
                         faces=F)
    rho = rho.astype(np.float32).astype(float)  # what the file holds
    rng = np.random.default_rng(77)
    n = 250
    X = surface_points(V, F, n, rng, rho)
    normal_jitter = rng.normal(0, 1e-3 * ext, X.shape)  # sites need not lie on the surface
    X = X + normal_jitter
    spacing2 = ref.mesh_area(V, F) / n
    W = rng.uniform(-0.3, 0.3, n) * spacing2
    T = rng.uniform(0.5, 1.5, n)
    T *= ref.mesh_mass(V, F, rho) / T.sum()
    samples = tmp_path / "s.ply"
    ref.write_ply_points(str(samples), [("x", "double", X[:, 0]), ("y", "double", X[:, 1]),
                                        ("z", "double", X[:, 2]), ("weight", "double", W),
                                        ("capacity", "double", T)])
    out = run("metrics", mesh, samples, "--json", "--density", "density", "--cells", tmp_path / "c.ply")
    r = ref.reference_metrics(V, F, rho, X, W, T)
    j = json.loads(out.stdout)
    compare(j, str(tmp_path / "c.ply"), r, n)
    assert j["weighted"] is True and j["targets_given"] is True


def test_generated_open_surface_with_hidden_sites(tmp_path):
    # height field over [0,1]^2 (open boundary), 40x30 quads -> 2400 triangles
    nx, ny = 40, 30
    xs, ys = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 0.75, ny + 1), indexing="ij")
    V = np.stack([xs.ravel(), ys.ravel(), 0.2 * np.sin(4 * xs.ravel()) * np.cos(5 * ys.ravel())], axis=1)
    idx = lambda i, j: i * (ny + 1) + j  # noqa: E731
    F = np.array([t for i in range(nx) for j in range(ny)
                  for t in ((idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)), (idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)))])
    off = tmp_path / "hf.off"
    with open(off, "w") as f:
        f.write(f"OFF\n{len(V)} {len(F)} 0\n")
        np.savetxt(f, V, fmt="%.17g")
        np.savetxt(f, np.c_[np.full(len(F), 3), F], fmt="%d")
    rng = np.random.default_rng(5)
    n = 200
    X = surface_points(V, F, n, rng)
    W = np.zeros(n)
    W[:5] = -1.0          # hidden: empty cells
    X[5] += [0, 0, 3.0]   # far above the surface: empty cell
    samples = tmp_path / "s.ply"
    ref.write_ply_points(str(samples), [("x", "double", X[:, 0]), ("y", "double", X[:, 1]),
                                        ("z", "double", X[:, 2]), ("weight", "double", W)], binary=False)
    out = run("metrics", off, samples, "--json", "--cells", tmp_path / "c.ply")
    r = ref.reference_metrics(V, F, None, X, W)
    assert r["empty_cells"] >= 6
    compare(json.loads(out.stdout), str(tmp_path / "c.ply"), r, n)


def test_thread_count_does_not_change_output(elk, tmp_path):
    path, V, F = elk
    X = surface_points(V, F, 2000, np.random.default_rng(9))
    xyz = tmp_path / "p.xyz"
    np.savetxt(xyz, X, fmt="%.17g")
    a = run("metrics", path, xyz, "--json", "--threads", 1).stdout
    b = run("metrics", path, xyz, "--json", "--threads", 2).stdout
    assert a == b
    table = run("metrics", path, xyz).stdout  # human-readable form
    assert "delta_min" in table and "valence" in table


@pytest.mark.parametrize("case", ["missing_mesh", "missing_samples", "bad_xyz", "short_xyz",
                                  "bad_target", "no_points", "bad_flag", "no_args"])
def test_bad_input_gives_one_line_error(elk, tmp_path, case):
    path = elk[0]
    xyz = tmp_path / "p.xyz"
    np.savetxt(xyz, surface_points(elk[1], elk[2], 10, np.random.default_rng(1)))
    args = {"missing_mesh": [tmp_path / "nope.off", xyz],
            "missing_samples": [path, tmp_path / "nope.xyz"],
            "bad_xyz": [path, tmp_path / "bad.xyz"],
            "short_xyz": [path, tmp_path / "short.xyz"],
            "bad_target": [path, tmp_path / "t.ply"],
            "no_points": [path, tmp_path / "empty.xyz"],
            "bad_flag": [path, xyz, "--frobnicate"],
            "no_args": []}[case]
    (tmp_path / "bad.xyz").write_text("0 0 0\n1 2 nan\n")
    (tmp_path / "short.xyz").write_text("0 0 0\n1 2\n")
    (tmp_path / "empty.xyz").write_text("# nothing\n")
    ref.write_ply_points(str(tmp_path / "t.ply"), [("x", "double", [0, 1]), ("y", "double", [0, 1]),
                                                   ("z", "double", [0, 1]), ("capacity", "double", [1, -1])])
    p = run("metrics", *args, check=False)
    assert p.returncode != 0
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("capscatter metrics: error: "), p.stderr
    assert p.stdout == ""
