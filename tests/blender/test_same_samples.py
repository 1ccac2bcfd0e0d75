"""The same mesh, counts and seed give the same samples, byte for byte, in this Blender as in the
CLI (`capscatter sample`), with the library bundled in the add-on loaded next to this Blender's
own libraries (bpy ships its own TBB). tests/blender/run.sh runs this in every Blender of the
matrix, so all of them give the CLI's bytes. The transform is part of it: the surface the
add-on hands the sampler (in the object's frame: world axes and scale, origin at the object's
origin) is checked against the transform computed here in plain Python."""

import os
import struct
import subprocess

import bpy
import numpy as np

import capacity_scatter as cs
from conftest import ROOT, grid_object

COUNT, SEED, TOL = 150, 11, 1e-3


def _cli():
    build = os.environ.get("CAPSCATTER_BUILD", os.path.join(ROOT, "build"))
    path = os.path.join(build, "bin", "capscatter")
    assert os.path.isfile(path), "no %s: build the project first" % path
    return path


def read_ply_columns(path):
    """{name: array} of the vertex element of a binary little-endian PLY (as the CLI writes)."""
    types = {"double": "d", "float": "f", "int": "i", "uchar": "B"}
    with open(path, "rb") as f:
        assert f.readline().strip() == b"ply"
        names, fmt, count = [], "<", 0
        while True:
            words = f.readline().decode().split()
            if words[0] == "format":
                assert words[1] == "binary_little_endian", words
            elif words[0] == "element":
                assert words[1] == "vertex", words
                count = int(words[2])
            elif words[0] == "property":
                fmt += types[words[1]]
                names.append(words[2])
            elif words[0] == "end_header":
                break
        rows = list(struct.iter_unpack(fmt, f.read(struct.calcsize(fmt) * count)))
    assert len(rows) == count
    return {n: np.array([r[i] for r in rows]) for i, n in enumerate(names)}


def _terrain():
    """A bumpy grid whose world matrix rotates, scales unevenly and translates it."""
    obj = grid_object("Terrain", 14, 11, -1.3, 1.7, -0.9, 1.1)
    for v in obj.data.vertices:
        x, y, _ = v.co
        v.co.z = 0.15 * np.sin(2.1 * x) * np.cos(1.7 * y)
    obj.location = (0.3, -1.7, 0.45)
    obj.rotation_euler = (0.4, -0.25, 1.1)
    obj.scale = (1.3, 0.7, 1.9)
    bpy.context.view_layer.update()
    return obj


def _frame_in_python(obj):
    """Every coordinate as (m0 x + m1 y) + m2 z with Python floats (IEEE doubles)."""
    m = [[float(e) for e in row] for row in obj.matrix_world]
    out = []
    for v in obj.data.vertices:
        x, y, z = (float(c) for c in v.co)
        out.append([(m[i][0] * x + m[i][1] * y) + m[i][2] * z for i in range(3)])
    return np.array(out)


def spy_on_sampler(monkeypatch):
    """Make cs.native.sample record what it is handed (vertices, triangles, density) and what it
    returns (result) in the dict this returns."""
    seen = {}
    sample = cs.native.sample

    def spy(mesh, *args, **kwargs):
        seen["vertices"], seen["triangles"] = mesh.vertices.copy(), mesh.triangles.copy()
        seen["density"] = None if mesh.density is None else mesh.density.copy()
        seen["result"] = sample(mesh, *args, **kwargs)
        return seen["result"]

    monkeypatch.setattr(cs.native, "sample", spy)
    return seen


def cli_samples(tmp_path, vertices, triangles, *args):
    """`capscatter sample` on that surface (an OFF with every digit) with these arguments; the
    columns of its output."""
    mesh_path = tmp_path / "surface.off"
    with open(mesh_path, "w") as f:
        f.write("OFF\n%d %d 0\n" % (len(vertices), len(triangles)))
        f.writelines("%r %r %r\n" % tuple(v) for v in vertices.tolist())
        f.writelines("3 %d %d %d\n" % tuple(t) for t in triangles.tolist())
    out = tmp_path / "cli.ply"
    proc = subprocess.run([_cli(), "sample", str(mesh_path), *map(str, args), "-o", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return read_ply_columns(out)


def test_same_samples_as_the_cli(tmp_path, monkeypatch):
    obj = _terrain()
    seen = spy_on_sampler(monkeypatch)
    pts = cs.scatter(obj, count=COUNT, seed=SEED, tolerance=TOL)
    assert seen["vertices"].tobytes() == _frame_in_python(obj).tobytes()

    cli = cli_samples(tmp_path, seen["vertices"], seen["triangles"], "-n", COUNT, "--seed", SEED,
                      "--tolerance", repr(TOL))
    assert len(cli["x"]) == COUNT
    cli_positions = np.stack([cli["x"], cli["y"], cli["z"]], axis=1)
    assert seen["result"].positions.tobytes() == cli_positions.tobytes()
    assert seen["result"].weights.tobytes() == cli["weight"].tobytes()
    # The point object holds those positions in the object's local space (as float32).
    co = np.empty(COUNT * 3, np.float32)
    pts.data.vertices.foreach_get("co", co)
    local = cs.transform.local_positions(cli_positions, obj.matrix_world)
    assert co.tobytes() == local.astype(np.float32).tobytes()
