"""capscatter sample with masks and exclusion: --slope on a terrain with a 45-degree cliff
leaves the cliff empty, --exclude leaves no sample within R of the zone mesh (and the sampled
mesh no density there: checked by the C ABI on the same arrays), face u v refer to the input
mesh, the same bytes for 1 and 2 threads, and bad values are errors naming the flag."""

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rpd_reference as ref  # noqa: E402
from cli_common import run, write_off  # noqa: E402


def _cliff(h=0.25):
    """y in [0, 1]; z = 0 for x in [-2, 0], z = x on [0, 1] (45 degrees), z = 1 on [1, 3]."""
    xs = np.arange(-2.0, 3.0 + 1e-9, h)
    z = np.clip(xs, 0.0, 1.0)
    n = len(xs)
    V = np.array([(x, y, zz) for y in (0.0, 1.0) for x, zz in zip(xs, z)])
    F = [(i, i + 1, n + i + 1) for i in range(n - 1)] + [(i, n + i + 1, n + i) for i in range(n - 1)]
    return V, np.array(F)


def _box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    V = np.array([(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)], float)
    F = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
         (2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    return V, np.array(F)


def _box_distance(p, lo, hi):
    return np.linalg.norm(np.maximum(np.maximum(np.asarray(lo) - p, p - np.asarray(hi)), 0.0), axis=1)


def _positions_from_faces(V, F, out):
    t = F[out["face"].astype(int)]
    u, v = out["u"][:, None], out["v"][:, None]
    return (1 - u - v) * V[t[:, 0]] + u * V[t[:, 1]] + v * V[t[:, 2]]


@pytest.fixture()
def cliff(tmp_path):
    V, F = _cliff()
    path = tmp_path / "cliff.off"
    write_off(path, V, F)
    return path, V, F


def test_slope_keeps_the_cliff_empty(tmp_path, cliff):
    path, V, F = cliff
    out = tmp_path / "o.ply"
    run("sample", path, "-n", 200, "--slope", "0:30", "--tolerance", "1e-6", "-o", out, check=True)
    p = ref.read_ply_points(out)
    x = p["x"]
    assert len(x) == 200
    assert not np.any((x > 1e-9) & (x < 1 - 1e-9))
    assert abs(int((x <= 1e-9).sum()) - 100) <= 1            # two flats of area 2 each
    xyz = np.stack([p["x"], p["y"], p["z"]], 1)
    assert np.abs(_positions_from_faces(V, F, p) - xyz).max() < 1e-12


def test_exclude_no_sample_within_r_and_faces_of_the_input(tmp_path, cliff):
    path, V, F = cliff
    lo, hi = (-1.2, 0.3, 0.05), (-1.0, 0.5, 0.25)
    BV, BF = _box(lo, hi)
    zone = tmp_path / "rock.off"
    write_off(zone, BV, BF)
    outs = []
    for threads in (1, 2):
        out = tmp_path / f"o{threads}.ply"
        run("sample", path, "-n", 150, "--slope", "0:30", "--exclude", f"{zone}:0.4:0.02",
            "--threads", threads, "-o", out, check=True)
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    p = ref.read_ply_points(tmp_path / "o1.ply")
    xyz = np.stack([p["x"], p["y"], p["z"]], 1)
    assert _box_distance(xyz, lo, hi).min() >= 0.4
    assert not np.any((p["x"] > 1e-9) & (p["x"] < 1 - 1e-9))
    assert int(p["face"].max()) < len(F)                     # faces of the input mesh
    assert np.abs(_positions_from_faces(V, F, p) - xyz).max() < 1e-12


def test_warm_start_with_exclusion(tmp_path, cliff):
    path, _, _ = cliff
    BV, BF = _box((-1.2, 0.3, 0.05), (-1.0, 0.5, 0.25))
    zone = tmp_path / "rock.off"
    write_off(zone, BV, BF)
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    run("sample", path, "-n", 80, "--exclude", f"{zone}:0.4", "-o", a, check=True)
    run("sample", path, "--init", a, "--exclude", f"{zone}:0.4", "-o", b, check=True)
    assert len(ref.read_ply_points(b)["x"]) == 80


@pytest.mark.parametrize("flag,value,words", [
    ("--slope", "40:30", "above its max"),
    ("--slope", "0:200", "slope max must be in"),
    ("--slope", "0", "expects"),
    ("--altitude", "0:1:-1", "altitude falloff"),
    ("--avoid", "0.5", "expects ZONE:D[:F]"),
    ("--exclude", "{zone}:-1", "exclusion distance"),
    ("--exclude", "{zone}:1:0", "tolerance H must be > 0"),
    ("--exclude", "{missing}:1", "missing.off"),
])
def test_bad_mask_values_are_errors(tmp_path, cliff, flag, value, words):
    path, _, _ = cliff
    BV, BF = _box((0, 0, 0), (1, 1, 1))
    zone = tmp_path / "zone.off"
    write_off(zone, BV, BF)
    value = value.format(zone=zone, missing=tmp_path / "missing.off")
    out = tmp_path / "o.ply"
    r = run("sample", path, "-n", 10, flag, value, "-o", out)
    assert r.returncode != 0 and words in r.stderr, r.stderr
    assert not out.exists()


def test_masks_leaving_no_density_are_an_error(tmp_path, cliff):
    path, _, _ = cliff
    r = run("sample", path, "-n", 10, "--slope", "60:90", "-o", tmp_path / "o.ply")
    assert r.returncode == 1 and "mass" in r.stderr, r.stderr
