"""Sampling elsewhere (exchange.py): export_surface writes the evaluated surface, `capscatter
sample` (and the tiled runner, when build/tiles-venv exists) sample it, import_samples makes
the samples obj's ordinary result, and refuses, with the scene unchanged, a file that does not
belong to obj's current mesh or to the given groups."""

import os
import subprocess

import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from conftest import (ROOT, cube_object, grid_object, instances_by_object, point_data,
                      run_blender, snapshot)
from test_same_samples import _cli, read_ply_columns

BUILD = os.environ.get("CAPSCATTER_BUILD", os.path.join(ROOT, "build"))
TILES_PYTHON = os.path.join(BUILD, "tiles-venv", "bin", "python")
TILES_READY = os.path.join(BUILD, "tiles-venv", "requirements.sha256")  # written once complete
COUNTS = (120, 80)
CAPS = (1.0, 4.0)


def _terrain():
    """A bumpy grid under a Subdivision Surface modifier, rotated, scaled and moved."""
    obj = grid_object("Terrain", 6, 5, -1.3, 1.7, -0.9, 1.1)
    for v in obj.data.vertices:
        x, y, _ = v.co
        v.co.z = 0.2 * np.sin(2.1 * x) * np.cos(1.7 * y)
    obj.modifiers.new("Subdivision", "SUBSURF").levels = 1
    obj.location = (0.3, -1.7, 0.45)
    obj.rotation_euler = (0.2, -0.15, 1.1)
    obj.scale = (1.3, 0.7, 1.2)
    bpy.context.view_layer.update()
    return obj


def _groups(a, b):
    return [dict(instance=a, capacity=CAPS[0], name="small"),
            dict(instance=b, capacity=CAPS[1], name="big")]


def _sample(tmp_path, off, name="samples.ply", seed=5):
    out = tmp_path / name
    groups = ",".join("%r:%d" % (c, n) for c, n in zip(CAPS, COUNTS))
    proc = subprocess.run([_cli(), "sample", str(off), "-n", str(sum(COUNTS)), "--groups", groups,
                           "--seed", str(seed), "--tolerance", "1e-3", "-o", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture
def scene(tmp_path):
    obj = _terrain()
    a, b = cube_object("RockA"), cube_object("RockB", 0.08)
    info = cs.export_surface(obj, str(tmp_path / "terrain.off"))
    return obj, a, b, info


def _evaluated_triangles(obj):
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = ev.to_mesh()
    mesh.calc_loop_triangles()
    n = len(mesh.loop_triangles)
    ev.to_mesh_clear()
    return n


def test_export_writes_the_evaluated_loop_triangles(scene):
    obj, _, _, info = scene
    with open(info["path"]) as f:
        assert f.readline().strip() == "OFF"
        nv, nt, _ = (int(w) for w in f.readline().split())
    assert nt == info["triangles"] == _evaluated_triangles(obj)
    assert nt > 2 * len(obj.data.polygons)        # the modifier was applied
    assert nv == info["vertices"]


def _check_result(obj, pts, ply, a, b):
    assert pts.parent == obj and cs.api.results(obj) == [pts]
    assert obj.capacity_scatter.result == pts and pts.capacity_scatter.source == obj
    data = point_data(pts)
    positions = np.stack([ply["x"], ply["y"], ply["z"]], axis=1)
    local = cs.transform.local_positions(positions, obj.matrix_world)
    assert data["local"].astype(np.float32).tobytes() == local.astype(np.float32).tobytes()
    assert np.array_equal(data["group"], ply["group"])
    assert np.bincount(data["group"]).tolist() == list(COUNTS)
    assert np.allclose(data["weight"], ply["weight"].astype(np.float32))
    assert np.allclose(data["capacity"], ply["capacity"].astype(np.float32))
    # The achieved masses, measured on import, hold the capacities (the CLI's tolerance).
    assert np.max(np.abs(data["mass"] / data["capacity"] - 1)) < 2e-3
    assert sorted(data["id"].tolist()) == list(range(sum(COUNTS)))
    assert instances_by_object(pts) == {a.name: COUNTS[0], b.name: COUNTS[1]}
    assert [g.count for g in obj.capacity_scatter.groups] == list(COUNTS)


def test_import_makes_the_result_of_a_scatter(scene, tmp_path):
    obj, a, b, info = scene
    ply_path = _sample(tmp_path, info["path"])
    before = set(o.name for o in bpy.data.objects)
    pts = cs.import_samples(obj, str(ply_path), groups=_groups(a, b))
    assert set(o.name for o in bpy.data.objects) - before == {pts.name}
    _check_result(obj, pts, read_ply_columns(ply_path), a, b)
    assert not cs.result_info.is_out_of_date(obj)

    # A second import (other samples) replaces the result: still one, the same object.
    second = _sample(tmp_path, info["path"], "second.ply", seed=6)
    mesh_before = pts.data.name
    again = cs.import_samples(obj, str(second), groups=_groups(a, b))
    assert again == pts and cs.api.results(obj) == [pts]
    assert set(o.name for o in bpy.data.objects) - before == {pts.name}
    assert mesh_before in bpy.data.meshes and bpy.data.meshes[mesh_before] == pts.data
    assert len([m for m in bpy.data.meshes if m.name.startswith(pts.name)]) == 1
    _check_result(obj, pts, read_ply_columns(second), a, b)


def test_tiled_runner_round_trip(scene, tmp_path):
    if not os.path.exists(TILES_READY):
        pytest.skip("no complete %s (scripts/tiles_venv.sh makes it): the tiled runner is not "
                    "run" % os.path.dirname(TILES_READY))
    obj, a, b, info = scene
    out = tmp_path / "tiles.ply"
    groups = ",".join("%r:%d" % (c, n) for c, n in zip(CAPS, COUNTS))
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "addon"))
    proc = subprocess.run([TILES_PYTHON, "-m", "capscatter_tiles", info["path"], "--groups",
                           groups, "--tiles", "2x2", "--tolerance", "1e-3", "--workers", "1",
                           "--quiet", "-o", str(out)],
                          capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr
    pts = cs.import_samples(obj, str(out), groups=_groups(a, b))
    _check_result(obj, pts, read_ply_columns(out), a, b)


def _rewrite(src, dst, edit):
    """Copy the PLY ``src`` to ``dst`` with ``edit(rows)`` applied to its records."""
    raw = open(src, "rb").read()
    cut = raw.index(b"end_header\n") + len(b"end_header\n")
    record = np.dtype([(n, "<i4" if n in ("group", "face") else "<f8") for n in
                       ("x", "y", "z", "nx", "ny", "nz", "weight", "capacity", "group", "face",
                        "u", "v")])
    rows = np.frombuffer(raw[cut:], dtype=record).copy()
    edit(rows)
    with open(dst, "wb") as f:
        f.write(raw[:cut] + rows.tobytes())
    return dst


def _set(name, index, value):
    def edit(rows):
        rows[name][index] = value
    return edit


@pytest.fixture
def imported(scene, tmp_path):
    """obj with an imported result, and the PLY it came from."""
    obj, a, b, info = scene
    ply = _sample(tmp_path, info["path"])
    cs.import_samples(obj, str(ply), groups=_groups(a, b))
    return obj, a, b, str(ply)


@pytest.mark.parametrize("case, message", [
    ("face", "triangle .* but the surface has"),
    ("nan", "non-finite x"),
    ("truncated", "truncated"),
    ("moved", "the mesh changed since it was exported"),
    ("groups", "group 1, but 1 group"),
    ("capacity", "does not match the relative capacities"),
    ("count", "group 0 holds 120 samples in the file, 100 were given"),
    ("modifier", "the mesh changed|but the surface has|area"),
    ("edited", "the mesh changed"),
])
def test_refused_files_leave_the_scene_unchanged(imported, tmp_path, case, message):
    obj, a, b, ply = imported
    groups = _groups(a, b)
    path = str(tmp_path / "bad.ply")
    if case == "face":
        _rewrite(ply, path, _set("face", 7, 10 ** 6))
    elif case == "nan":
        _rewrite(ply, path, _set("x", 3, np.nan))
    elif case == "truncated":
        open(path, "wb").write(open(ply, "rb").read()[:-13])
    elif case == "moved":
        def lift(rows):
            rows["z"][0] += 0.05
        _rewrite(ply, path, lift)
    else:
        path = ply
        if case == "groups":
            groups = groups[:1]
        elif case == "capacity":
            groups[1]["capacity"] = 2.0
        elif case == "count":
            groups[0]["count"] = 100
        elif case == "modifier":
            obj.modifiers["Subdivision"].levels = 2
        elif case == "edited":
            obj.data.vertices[9].co.z += 0.05
            obj.data.update()
    before = snapshot()
    data = point_data(obj.capacity_scatter.result)
    with pytest.raises(cs.ScatterError, match=message):
        cs.import_samples(obj, path, groups=groups)
    assert snapshot() == before
    after = point_data(obj.capacity_scatter.result)
    assert after["local"].tobytes() == data["local"].tobytes()


def test_a_file_for_another_object_is_refused(scene, tmp_path):
    obj, a, b, info = scene
    ply = _sample(tmp_path, info["path"])
    other = grid_object("Other", 6, 5, -1.3, 1.7, -0.9, 1.1)
    before = snapshot()
    with pytest.raises(cs.ScatterError, match="nothing was changed"):
        cs.import_samples(other, str(ply), groups=_groups(a, b))
    assert snapshot() == before


def test_cli_round_trip(scene, tmp_path):
    """The Blender command line: --export-surface, then --import-samples into a saved .blend."""
    obj, a, b, _ = scene
    vg = obj.vertex_groups.new(name="dens")
    vg.add(list(range(len(obj.data.vertices))), 0.5, "REPLACE")
    vg.add([0, 1, 2], 1.0, "REPLACE")
    blend = str(tmp_path / "scene.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True)
    cli_py = os.path.join(ROOT, "addon", "capacity_scatter", "cli.py")

    def blender(*args):
        return run_blender([blend, "-P", cli_py, "--"] + list(args))

    off = str(tmp_path / "cli.off")
    proc = blender("--object", obj.name, "--export-surface", off)
    assert proc.returncode == 0, proc.stderr
    api_off = cs.export_surface(obj, str(tmp_path / "api.off"))["path"]
    assert open(off).read() == open(api_off).read()
    dens = str(tmp_path / "cli_density.ply")
    proc = blender("--object", obj.name, "--export-surface", dens, "--density", "vgroup:dens")
    assert proc.returncode == 0, proc.stderr
    api_dens = cs.export_surface(obj, str(tmp_path / "api.ply"), ("VERTEX_GROUP", "dens"))
    assert open(dens, "rb").read() == open(api_dens["path"], "rb").read()
    ply = _sample(tmp_path, off)
    out = str(tmp_path / "out.blend")
    proc = blender("--object", obj.name, "--import-samples", str(ply),
                   "--group", "%s::%r" % (a.name, CAPS[0]),
                   "--group", "%s::%r" % (b.name, CAPS[1]), "--output", out)
    assert proc.returncode == 0, proc.stderr
    assert "%d samples" % sum(COUNTS) in proc.stdout
    proc = blender("--object", obj.name, "--import-samples", str(ply),
                   "--group", "%s::%r" % (a.name, CAPS[0]), "--output", out + "2.blend")
    assert proc.returncode == 2 and "but 1 group" in proc.stderr
    assert not os.path.exists(out + "2.blend")
    for flag in (["--feature-angle", "0"], ["--display-percentage", "50"], ["--count", "7"]):
        proc = blender("--object", obj.name, "--import-samples", str(ply),
                       "--group", "%s::%r" % (a.name, CAPS[0]),
                       "--group", "%s::%r" % (b.name, CAPS[1]), "--output", out + "3.blend",
                       *flag)
        assert proc.returncode == 2 and "--import-samples takes no %s" % flag[0] in proc.stderr
        assert not os.path.exists(out + "3.blend")


def _op(name, obj, **kw):
    with bpy.context.temp_override(object=obj, active_object=obj):
        return getattr(bpy.ops.capacity_scatter, name)(**kw)


def test_operators_use_the_panels_groups(scene, tmp_path):
    obj, a, b, info = scene
    off = str(tmp_path / "op.off")
    assert _op("export_surface", obj, filepath=off) == {"FINISHED"}
    assert open(off).read() == open(info["path"]).read()
    st = obj.capacity_scatter
    st.count_mode = "PER_GROUP"
    for inst, cap in ((a, CAPS[0]), (b, CAPS[1])):
        g = st.groups.add()
        g.instance_type = "OBJECT"
        g.instance_object = inst
        g.capacity = cap
        g.count = 7                      # the file's counts replace these
    ply = _sample(tmp_path, off)
    assert _op("import_samples", obj, filepath=str(ply)) == {"FINISHED"}
    pts = st.result
    _check_result(obj, pts, read_ply_columns(ply), a, b)
    st.groups[1].capacity = 3.0          # no longer the file's ratio: refused, nothing changed
    before = snapshot()
    with pytest.raises(RuntimeError, match="does not match the relative capacities"):
        _op("import_samples", obj, filepath=str(ply))   # background: a reported error raises
    assert snapshot() == before


def test_a_painted_density_goes_through_a_ply(scene, tmp_path):
    obj, a, b, _ = scene
    vg = obj.vertex_groups.new(name="dens")
    for v in obj.data.vertices:
        vg.add([v.index], 1.0 if v.co.x > 0.2 else 0.25, "REPLACE")
    density = ("VERTEX_GROUP", "dens")
    with pytest.raises(cs.ScatterError, match="written as PLY"):
        cs.export_surface(obj, str(tmp_path / "d.off"), density)
    info = cs.export_surface(obj, str(tmp_path / "d.ply"), density)
    assert info["mass"] < 0.9 * info["area"]
    out = tmp_path / "d_samples.ply"
    groups = ",".join("%r:%d" % (c, n) for c, n in zip(CAPS, COUNTS))
    proc = subprocess.run([_cli(), "sample", info["path"], "--density", "density", "--groups",
                           groups, "--tolerance", "1e-3", "-o", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    before = snapshot()
    with pytest.raises(cs.ScatterError, match="sampled with another density"):
        cs.import_samples(obj, str(out), groups=_groups(a, b))      # uniform: not this file
    assert snapshot() == before
    pts = cs.import_samples(obj, str(out), groups=_groups(a, b), density=density)
    _check_result(obj, pts, read_ply_columns(out), a, b)
    assert obj.capacity_scatter.density_source == "VERTEX_GROUP"
    assert obj.capacity_scatter.density_vertex_group == "dens"
    # The operators take the panel's density (stored by the import): the same bytes.
    op_path = str(tmp_path / "op_d.ply")
    assert _op("export_surface", obj, filepath=op_path) == {"FINISHED"}
    assert open(op_path, "rb").read() == open(info["path"], "rb").read()
    assert _op("import_samples", obj, filepath=str(out)) == {"FINISHED"}
    assert cs.api.results(obj) == [pts]
    # The denser half (4x) holds more samples per area.
    x = point_data(pts)["local"][:, 0]
    assert (x > 0.5).sum() > 2 * (x < -0.1).sum()


def test_the_import_is_the_scatter_it_stands_for(scene, tmp_path):
    """The same surface, counts and seed through the CLI and imported, or scattered here: the
    same result (positions, normals, attributes, instances)."""
    obj, a, b, info = scene
    groups = [dict(g, count=c) for g, c in zip(_groups(a, b), COUNTS)]
    here = point_data(cs.scatter(obj, groups=groups, seed=5, tolerance=1e-3))
    imported = point_data(cs.import_samples(obj, str(_sample(tmp_path, info["path"])),
                                            groups=groups, seed=5))
    for key in ("local", "sample_normal", "group", "capacity", "weight", "id", "footprint"):
        assert imported[key].tobytes() == here[key].tobytes(), key
    assert np.allclose(imported["mass"], here["mass"], rtol=1e-9)
