"""A warm start whose samples lie far from this surface (the layout of another mesh or shape)
is refused with one line; the same mesh's layout still warm-starts in place.

The CLI is $CAPSCATTER_BUILD/bin/capscatter (CAPSCATTER_BUILD defaults to <repo>/build)."""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rpd_reference as ref  # noqa: E402
from cli_common import grid_mesh, run, write_off  # noqa: E402


def test_init_far_from_the_surface_is_refused(tmp_path):
    """Faces within range, but the samples lie off this surface: projected, they would pile up."""
    a, b, prev, out = tmp_path / "a.off", tmp_path / "b.off", tmp_path / "prev.ply", tmp_path / "o.ply"
    V, F = grid_mesh(8)
    write_off(a, V, F)
    write_off(b, V * np.array([0.3, 0.3, 1.0]), F)  # same faces, a third of the size
    run("sample", a, "-n", 40, "-o", prev, check=True)
    p = run("sample", b, "--init", prev, "-o", out)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode != 0 and len(lines) == 1 and "spacings from the surface" in lines[0], p.stderr
    assert not out.exists()


def test_init_of_the_same_mesh_still_works(tmp_path):
    a, prev, out = tmp_path / "a.off", tmp_path / "prev.ply", tmp_path / "o.ply"
    write_off(a, *grid_mesh(8))
    run("sample", a, "-n", 40, "-o", prev, check=True)
    run("sample", a, "--init", prev, "-o", out, check=True)
    p0, p1 = ref.read_ply_points(str(prev)), ref.read_ply_points(str(out))
    assert np.array_equal(p0["x"], p1["x"]) and np.array_equal(p0["face"], p1["face"])
