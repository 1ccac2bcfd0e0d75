"""Hostile input files against the CLI readers (tests/corpus/, also the fuzz targets' seeds):
every case ends within seconds with one printable line naming the input (or a correct
result), allocates no more than a small multiple of the file's size, and writes nothing; an
output never replaces an input; a warm start from another mesh is refused; the flag table.

The CLI is $CAPSCATTER_BUILD/bin/capscatter (CAPSCATTER_BUILD defaults to <repo>/build)."""

import json
import os
import subprocess
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_common import CLI, REPO, grid_mesh, run, write_off  # noqa: E402

CORPUS = os.path.join(REPO, "tests", "corpus")
SITES = os.path.join(CORPUS, "fuzz_points", "good_sites.ply")
TETRA = os.path.join(CORPUS, "fuzz_off", "good_tetra.off")

# corpus file -> None (reads fine) or a piece of the expected error line
EXPECTED = {
    "fuzz_off": {
        "good_tetra.off": None, "good_quads_comments.off": None, "binary_good.off": None,
        "huge_face_count.off": "truncated at face 1", "huge_counts_2e9.off": "truncated at face 1",
        "huge_vertex_count.off": "truncated at vertex 2",
        "face_zero_vertices.off": "face 4 has 0 vertices", "face_two_vertices.off": "face 4 has 2 vertices",
        "face_float_index.off": "'2.5' is not a vertex index",
        "face_huge_corner_count.off": "lists fewer than 1000000000 vertices",
        "face_index_out_of_range.off": "out of range", "control_bytes_header.off": "not an OFF file",
        "four_dimensional.off": "not an OFF file of 3D points", "coords_1e77.off": "scale the mesh down",
        "coords_1e-80.off": "too small", "binary_truncated.off": "more than its 53 bytes hold",
        "binary_huge_corner_count.off": "truncated or malformed",
    },
    "fuzz_obj": {
        "good_tetra.obj": None, "face_two_vertices.obj": "face 0 has 2 vertices",
        "face_no_vertices.obj": "face 0 has 0 vertices", "face_float_index.obj": "'3.5' is not a vertex index",
        "face_index_zero.obj": "'0' is not a vertex index", "face_relative_beyond.obj": "out of range",
        "control_bytes.obj": "is not a vertex index",
    },
    "fuzz_ply": {
        "good_density.ply": None, "empty_element_huge_count.ply": None,
        "huge_vertex_count.ply": "declares 100000000 records",
        "binary_huge_vertex_count.ply": "declares 100000000 records", "float_index.ply": "not an integer",
        "face_two_vertices.ply": "face 0 has 2 vertices", "face_zero_vertices.ply": "face 0 has 0 vertices",
        "list_huge_count.ply": "truncated or malformed", "density_1e-320.ply": "scale up the density",
        "density_1.7e308.ply": "scale down the density", "control_bytes_format.ply": "unsupported PLY format",
    },
    "fuzz_stl": {"good_binary.stl": None, "good_ascii.stl": None,
                 "binary_count_lies.stl": "declares 1000000 triangles"},
    "fuzz_points": {
        "good_sites.ply": None, "sites_1e300.ply": "times its size",
        "huge_count.ply": "declares 1000000000 records", "binary_huge_count.ply": "declares 500000000 records",
        "truncated.ply": "declares 2 records", "no_end_header.ply": "no end_header",
    },
    "fuzz_xyz": {"good.xyz": None, "far.xyz": "times its size", "nan.xyz": "not a finite number",
                 "two_columns.xyz": "expected 'x y z'", "control_bytes.xyz": "is not a finite number"},
}


def run_measured(args, tmp_path, timeout=30):
    """Run the CLI under /usr/bin/time; returns (returncode, stdout, stderr, peak resident
    memory in bytes)."""
    peak_file = tmp_path / "peak.txt"
    try:
        p = subprocess.run(["/usr/bin/time", "-f", "%M", "-o", str(peak_file), CLI, *map(str, args)],
                           capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise AssertionError(f"capscatter {' '.join(map(str, args))} did not finish in {timeout} s")
    peak = int(peak_file.read_text().split()[-1]) * 1024
    return p.returncode, p.stdout.decode("utf-8", "replace"), p.stderr.decode("utf-8", "replace"), peak


def check_error_line(stderr, needle, path):
    lines = [ln for ln in stderr.split("\n") if ln]
    assert len(lines) == 1 and "error:" in lines[0], stderr
    line = lines[0]
    assert all(c == "\t" or ord(c) >= 0x20 and ord(c) != 0x7f for c in line), repr(line)
    assert needle in line, line
    assert os.path.basename(path) in line, f"the error does not name the input: {line}"
    return line


def command_for(kind, path, out):
    if kind == "fuzz_ply":
        return ["cells", path, SITES, "-o", out, "--density", "density"]
    if kind in ("fuzz_off", "fuzz_obj", "fuzz_stl"):
        return ["cells", path, SITES, "-o", out]
    if kind == "fuzz_points":
        return ["cells", TETRA, path, "-o", out]
    return ["metrics", TETRA, path, "--json"]


CASES = [(kind, name) for kind, table in EXPECTED.items() for name in table]


def test_every_corpus_file_has_an_expectation():
    for kind in EXPECTED:
        assert sorted(os.listdir(os.path.join(CORPUS, kind))) == sorted(EXPECTED[kind]), kind


@pytest.mark.parametrize("kind, name", CASES)
def test_corpus_case(tmp_path, kind, name):
    path = os.path.join(CORPUS, kind, name)
    out = tmp_path / "out.ply"
    code, stdout, stderr, peak = run_measured(command_for(kind, path, out), tmp_path)
    # The process itself (libraries, TBB) takes about 6 MB here; the file's own share is small.
    assert peak < 32e6 + 32 * os.path.getsize(path), f"peak memory {peak / 1e6:.0f} MB"
    needle = EXPECTED[kind][name]
    if needle is None:
        assert code == 0, stderr
        if kind == "fuzz_xyz":
            json.loads(stdout)
        else:
            assert out.exists()
        return
    assert code != 0
    check_error_line(stderr, needle, path)
    assert not out.exists() and stdout == ""


def test_control_bytes_are_escaped(tmp_path):
    path = os.path.join(CORPUS, "fuzz_off", "control_bytes_header.off")
    p = run("cells", path, SITES, "-o", tmp_path / "o.ply")
    assert "\\x1b[31mOFF\\x07" in p.stderr and "\x1b" not in p.stderr and "\x07" not in p.stderr
    weird = tmp_path / "line\nbreak\x1b.off"
    weird.write_text("OFF\n")
    p = run("cells", weird, SITES, "-o", tmp_path / "o.ply")
    assert "line\\x0abreak\\x1b.off" in p.stderr and len(p.stderr.strip().split("\n")) == 1


# ---- outputs never replace inputs ------------------------------------------------------------

@pytest.fixture
def files(tmp_path):
    mesh = tmp_path / "mesh.off"
    mesh.write_bytes(open(TETRA, "rb").read())
    sites = tmp_path / "sites.ply"
    sites.write_bytes(open(SITES, "rb").read())
    prev = tmp_path / "prev.ply"
    run("sample", mesh, "-n", 6, "-o", prev, check=True)
    os.symlink(mesh, tmp_path / "link.off")
    return tmp_path, mesh, sites, prev


@pytest.mark.parametrize("args", [
    lambda d: ["sample", d / "mesh.off", "-n", 6, "-o", d / "mesh.off"],
    lambda d: ["sample", d / "mesh.off", "-n", 6, "-o", d / "o.ply", "--stats", d / "mesh.off"],
    lambda d: ["sample", d / "mesh.off", "-n", 6, "-o", d / "x.ply", "--stats", d / "x.ply"],
    lambda d: ["sample", d / "mesh.off", "-n", 6, "-o", d / "x.ply", "--stats", d / "." / "x.ply"],
    lambda d: ["sample", d / "mesh.off", "-n", 6, "--init", d / "prev.ply", "-o", d / "prev.ply"],
    lambda d: ["sample", d / "mesh.off", "-n", 6, "-o", d / "link.off"],
    lambda d: ["sample", d / "link.off", "-n", 6, "-o", d / ".." / d.name / "mesh.off"],
    lambda d: ["cells", d / "mesh.off", d / "sites.ply", "-o", d / "mesh.off"],
    lambda d: ["cells", d / "mesh.off", d / "sites.ply", "-o", d / "sites.ply"],
    lambda d: ["metrics", d / "mesh.off", d / "prev.ply", "--cells", d / "mesh.off"],
    lambda d: ["metrics", d / "mesh.off", d / "prev.ply", "--cells", d / "prev.ply"],
])
def test_an_output_never_replaces_an_input(files, args):
    d, mesh, sites, prev = files
    before = {p: p.read_bytes() for p in (mesh, sites, prev)}
    p = run(*args(d))
    assert p.returncode != 0
    line = check_error_line(p.stderr, "refusing to overwrite", "")
    assert "is the" in line
    for path, data in before.items():
        assert path.read_bytes() == data, f"{path} changed"
    assert not (d / "x.ply").exists() and not (d / "o.ply").exists()


# ---- a warm start from another mesh ----------------------------------------------------------

def test_init_from_a_mesh_with_more_faces_is_refused(tmp_path):
    big, small, prev, out = tmp_path / "big.off", tmp_path / "small.off", tmp_path / "prev.ply", tmp_path / "o.ply"
    write_off(big, *grid_mesh(12))
    write_off(small, *grid_mesh(3))
    run("sample", big, "-n", 40, "-o", prev, check=True)
    p = run("sample", small, "--init", prev, "-o", out)
    check_error_line(p.stderr, "a layout of another mesh", str(prev))
    assert not out.exists()


# ---- the flag table ----------------------------------------------------------------------------

@pytest.mark.parametrize("command, flags", [
    ("cells", ["-o", "--output", "--density", "--threads"]),
    ("sample", ["-n", "--groups", "--density", "--seed", "--threads", "--tolerance", "--no-randomness",
                "--max-rounds", "--reset-weights", "--init", "-o", "--output", "--stats"]),
    ("metrics", ["--json", "--density", "--threads", "--cells"]),
])
def test_help_lists_every_flag_of_the_table(command, flags):
    p = run(command, "--help", check=True)
    entries = [ln.replace(",", " ").split() for ln in p.stdout.splitlines() if ln.startswith("  -")]
    for flag in flags:
        assert any(flag in e[:3] for e in entries), flag


@pytest.mark.parametrize("args, needle", [
    (["sample", TETRA, "-n", 5, "-n", 6, "-o", "x.ply"], "-n is given twice"),
    (["sample", TETRA, "-n", 5, "--seed", -1, "-o", "x.ply"], "--seed must be in [0, "),
    (["sample", TETRA, "-n", 5, "--tolerance", 1, "-o", "x.ply"], "--tolerance must be in (0, 1)"),
    (["sample", TETRA, "-n", "5.5", "-o", "x.ply"], "-n expects an integer"),
    (["sample", TETRA, "-n", 5, "-o"], "-o needs a value"),
    (["sample", TETRA, "-n", 5, "--groups", "1:3000000000", "-o", "x.ply"], "--groups count must be in"),
    (["cells", TETRA, SITES, "-o", "x.ply", "--threads", 2000], "--threads must be in [0, 1024]"),
    (["metrics", TETRA, SITES, "--json", "--json"], "--json is given twice"),
    (["metrics", TETRA, SITES, "--bogus"], "unknown option '--bogus'"),
])
def test_flag_errors(tmp_path, args, needle):
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert p.returncode == 2
    check_error_line(p.stderr, needle, "")
    assert not (tmp_path / "x.ply").exists()


def test_double_dash_ends_the_options(tmp_path):
    dashed = tmp_path / "-mesh.off"
    dashed.write_bytes(open(TETRA, "rb").read())
    p = subprocess.run([CLI, "metrics", "--json", "--", "-mesh.off", SITES], capture_output=True, text=True,
                       timeout=60, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["n"] == 3
