"""The Adaptive density factor (local feature size): a scatter with density_feature_size = s
gives the CLI's bytes for `capscatter sample --density lfs --lfs-strength s` on the same
surface (so the add-on hands the library's adaptive density to the sampler unchanged), and a
bad strength is refused with the scene unchanged; the same through the command line's
--feature-size S."""

import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import grid_object
from test_same_samples import cli_samples, spy_on_sampler

COUNT, SEED, TOL, STRENGTH = 200, 5, 1e-3, 1.5


def _ridge():
    """A grid with a sharp ridge: the feature size, hence the density, varies across it."""
    obj = grid_object("Ridge", 16, 12, -1.0, 1.0, -0.8, 0.8)
    for v in obj.data.vertices:
        v.co.z = 0.6 * max(0.0, 0.35 - abs(v.co.x))
    bpy.context.view_layer.update()
    return obj


def test_feature_size_gives_the_cli_samples(tmp_path, monkeypatch):
    obj = _ridge()
    seen = spy_on_sampler(monkeypatch)
    cs.scatter(obj, count=COUNT, seed=SEED, tolerance=TOL, density_feature_size=STRENGTH)
    assert seen["density"].max() == 1.0 and seen["density"].min() < 0.5  # not uniform
    assert obj.capacity_scatter.density_feature_size == pytest.approx(STRENGTH)

    cli = cli_samples(tmp_path, seen["vertices"], seen["triangles"], "-n", COUNT, "--seed", SEED,
                      "--tolerance", repr(TOL), "--density", "lfs", "--lfs-strength", repr(STRENGTH))
    cli_positions = np.stack([cli["x"], cli["y"], cli["z"]], axis=1)
    assert seen["result"].positions.tobytes() == cli_positions.tobytes()


def test_bad_feature_size_is_refused():
    obj = _ridge()
    before = set(bpy.data.objects.keys())
    with pytest.raises(cs.ScatterError, match="density_feature_size must be a number in \\[0, 2\\]"):
        cs.scatter(obj, count=50, density_feature_size=2.5)
    assert set(bpy.data.objects.keys()) == before


def test_command_line_feature_size_gives_the_same_samples(tmp_path, monkeypatch, capsys):
    """`blender -c capacity_scatter ... --feature-size S` (its function, in this session) scatters
    with the Adaptive factor S: the CLI's bytes for --density lfs --lfs-strength S; a strength
    outside [0, 2] exits with status 2, saves nothing and names the domain."""
    obj = _ridge()
    seen = spy_on_sampler(monkeypatch)
    out = tmp_path / "out.blend"
    status = cs.cli.command(["--object", obj.name, "--count", str(COUNT), "--seed", str(SEED),
                             "--tolerance", repr(TOL), "--feature-size", repr(STRENGTH),
                             "--output", str(out)])
    assert status == 0 and out.is_file()
    cli = cli_samples(tmp_path, seen["vertices"], seen["triangles"], "-n", COUNT, "--seed", SEED,
                      "--tolerance", repr(TOL), "--density", "lfs", "--lfs-strength", repr(STRENGTH))
    assert seen["result"].positions.tobytes() == np.stack([cli["x"], cli["y"], cli["z"]], 1).tobytes()

    never = tmp_path / "never.blend"
    status = cs.cli.command(["--object", obj.name, "--count", "50", "--feature-size", "2.5",
                             "--output", str(never)])
    assert status == 2 and not never.exists()
    assert "density_feature_size must be a number in [0, 2]" in capsys.readouterr().err
