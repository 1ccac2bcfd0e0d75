"""Each parameter's domain and meaning is the same in the panel, the API and the Blender CLI
(parameters.py; the C ABI and the native CLI: tests/addon/test_native_domains.py)."""

import os

import bpy
import pytest

import capacity_scatter as cs
from capacity_scatter import parameters as P
from conftest import ADDON_DIR, TOL, cube_object, grid_object, run_blender, snapshot

CLI = os.path.join(ADDON_DIR, "capacity_scatter", "cli.py")


@pytest.fixture
def scene():
    plane = grid_object("Ground", 8, 8, -1, 1, -1, 1)
    rock = cube_object("Rock")
    return plane, rock


def _refused(plane, rock, message, **kw):
    calls = []
    before = snapshot()
    with pytest.raises(cs.ScatterError, match=message):
        cs.scatter(plane, count=20, groups=[dict(instance=rock)],
                   progress=lambda *a: calls.append(a), **kw)
    assert not calls, "refused only after sampling"
    assert snapshot() == before


@pytest.mark.parametrize("kw,message", [
    (dict(seed=2 ** 40), r"seed must be an integer in \[0, 2147483647\]"),
    (dict(seed=-1), r"seed must be an integer in \[0, 2147483647\]"),
    (dict(tolerance="x"), "tolerance must be a number, not 'x'"),
    (dict(tolerance=2.0), r"tolerance must be a number in \(0, 1\)"),
    (dict(max_rounds=-1), r"max_rounds must be an integer in \[0, 10000\], or None"),
    (dict(threads=-2), r"threads must be an integer in \[0, 1024\]"),
    (dict(randomness="no"), "randomness must be True or False"),
    (dict(density_exponent=0), "density_exponent must be a number > 0"),
])
def test_out_of_domain_is_refused_before_sampling(scene, kw, message):
    _refused(*scene, message, **kw)


def _rescatter(obj):
    with bpy.context.temp_override(object=obj, active_object=obj):
        return bpy.ops.capacity_scatter.scatter(warm=True)


def test_largest_seed_round_trips_through_the_panel(scene):
    plane, rock = scene
    seed = P.SEED.hi
    pts = cs.scatter(plane, count=30, groups=[dict(instance=rock)], seed=seed, tolerance=TOL)
    st = plane.capacity_scatter
    assert st.seed == seed
    assert cs.operators.job_from_settings(bpy.context, plane, False).settings.seed == seed
    assert _rescatter(plane) == {"FINISHED"} and st.result == pts
    st.seed = 5      # rebuilds the node tree with the new seed
    assert st.seed == 5


@pytest.mark.parametrize("max_rounds", [None, 0, 3])
def test_max_rounds_means_the_same_in_api_and_panel(scene, max_rounds):
    plane, rock = scene
    cs.scatter(plane, count=30, groups=[dict(instance=rock)], max_rounds=max_rounds,
               tolerance=TOL)
    st = plane.capacity_scatter
    assert st.max_rounds_auto == (max_rounds is None)
    job = cs.operators.job_from_settings(bpy.context, plane, False)
    assert job.settings.max_rounds == max_rounds
    if max_rounds is not None:
        assert st.max_rounds == max_rounds


def test_panel_limits_are_the_table(scene):
    plane, rock = scene
    st = plane.capacity_scatter
    g = st.groups.add()
    checks = [(st, "seed", P.SEED), (st, "tolerance", P.TOLERANCE),
              (st, "max_rounds", P.MAX_ROUNDS), (st, "count", P.COUNT),
              (st, "density_exponent", P.DENSITY_EXPONENT), (g, "count", P.GROUP_COUNT),
              (g, "share", P.SHARE), (g, "capacity", P.CAPACITY),
              (g, "random_spin", P.RANDOM_SPIN), (g, "scale_min", P.SCALE),
              (g, "scale_max", P.SCALE)]
    for owner, name, param in checks:
        prop = owner.bl_rna.properties[name]
        lim = param.blender_limits()
        assert prop.hard_min == pytest.approx(lim["min"], rel=1e-6), name
        assert param.contains(prop.hard_min), name
        if "max" in lim:
            assert prop.hard_max == pytest.approx(lim["max"], rel=1e-6), name
            assert param.contains(prop.hard_max), name
        assert prop.description == param.description, name
        if param.default is not None:
            assert prop.default == pytest.approx(param.default), name


@pytest.mark.parametrize("args,message", [
    (["--seed", str(2 ** 31)], r"seed must be an integer in [0, 2147483647]"),
    (["--tolerance", "2"], "tolerance must be a number in (0, 1)"),
    (["--max-rounds", "-1"], "max_rounds must be an integer in [0, 10000]"),
    (["--spin", "5"], "random_spin must be a number in [0, 1]"),
])
def test_blender_cli_uses_the_same_domains(tmp_path, args, message):
    grid_object("Ground", 4, 4, -1, 1, -1, 1)
    cube_object("Rock")
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    out = tmp_path / "out.blend"
    proc = run_blender([str(blend), "-P", CLI, "--", "--object", "Ground", "--count", "10",
                        "--group", "Rock", "--output", str(out)] + args)
    assert proc.returncode == 2, proc.stderr[-1000:]
    assert message in proc.stderr, proc.stderr[-1000:]
    assert not out.exists()
