"""The round trip's files without Blender (sample_files.py): the OFF the add-on exports, the
sample PLY it imports and every way such a PLY is refused."""

import os
import sys

import numpy as np
import pytest

from capacity_scatter import sample_files as sf

TILES_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))), "addon")


def test_no_bpy_imported():
    assert "bpy" not in sys.modules


def square():
    """A 2 x 1 rectangle as two triangles (area 2)."""
    v = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]], np.float64)
    t = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    return v, t


def samples_on(v, t, faces, bary, groups, capacities):
    faces, bary = np.asarray(faces), np.asarray(bary, np.float64)
    tri = t[faces]
    u, w = bary[:, 0], bary[:, 1]
    pos = ((1 - u - w)[:, None] * v[tri[:, 0]] + u[:, None] * v[tri[:, 1]]
           + w[:, None] * v[tri[:, 2]])
    n = len(faces)
    return {"positions": pos, "normals": np.tile([0.0, 0.0, 1.0], (n, 1)),
            "weights": np.zeros(n), "capacities": np.asarray(capacities, np.float64),
            "groups": np.asarray(groups, np.int64), "faces": faces.astype(np.int64),
            "barycentric": bary}


COLUMNS = [("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("nx", "<f8"), ("ny", "<f8"),
           ("nz", "<f8"), ("weight", "<f8"), ("capacity", "<f8"), ("group", "<i4"),
           ("face", "<i4"), ("u", "<f8"), ("v", "<f8")]


def ply_bytes(s, columns=COLUMNS, count=None, fmt="binary_little_endian"):
    """A PLY as `capscatter sample` writes it (the same header and columns)."""
    n = len(s["positions"])
    types = {"<f8": "double", "<i4": "int", "<f4": "float"}
    head = ["ply", "format %s 1.0" % fmt, "comment written by capscatter",
            "element vertex %d" % (n if count is None else count)]
    head += ["property %s %s" % (types[t], name) for name, t in columns]
    head.append("end_header")
    rows = np.empty(n, dtype=np.dtype(columns))
    src = {"x": s["positions"][:, 0], "y": s["positions"][:, 1], "z": s["positions"][:, 2],
           "nx": s["normals"][:, 0], "ny": s["normals"][:, 1], "nz": s["normals"][:, 2],
           "weight": s["weights"], "capacity": s["capacities"], "group": s["groups"],
           "face": s["faces"], "u": s["barycentric"][:, 0], "v": s["barycentric"][:, 1]}
    for name, _ in columns:
        rows[name] = src[name]
    return ("\n".join(head) + "\n").encode("ascii") + rows.tobytes()


@pytest.fixture
def good():
    v, t = square()
    s = samples_on(v, t, [0, 1, 1, 0], [[0.2, 0.3], [0.5, 0.1], [0.1, 0.8], [0.6, 0.0]],
                   [0, 1, 1, 0], [0.25, 0.75, 0.75, 0.25])
    return v, t, s


def write(tmp_path, data, name="s.ply"):
    p = tmp_path / name
    p.write_bytes(data)
    return str(p)


def test_reads_what_capscatter_writes(tmp_path, good):
    v, t, s = good
    back = sf.read_sample_ply(write(tmp_path, ply_bytes(s)))
    for key in s:
        assert np.array_equal(back[key], s[key]), key
    sf.check_on_surface(back, v, t, 2.0)
    assert sf.check_groups(back, [1.0, 3.0]) == [2, 2]
    assert sf.check_groups(back, [1.0, 3.0], [2, None]) == [2, 2]


def test_reads_the_tiled_runners_ply(tmp_path, good):
    sys.path.insert(0, TILES_DIR)
    try:
        from capscatter_tiles import files
    finally:
        sys.path.remove(TILES_DIR)
    _, _, s = good

    class Tiled:
        positions, normals, weights = s["positions"], s["normals"], s["weights"]
        capacities, groups, faces, barycentric = (s["capacities"], s["groups"], s["faces"],
                                                  s["barycentric"])
    back = sf.read_sample_ply(write(tmp_path, files.sample_ply_bytes(Tiled)))
    for key in s:
        assert np.array_equal(back[key], s[key]), key


def test_columns_in_another_order_and_extra_ones(tmp_path, good):
    _, _, s = good
    cols = list(reversed(COLUMNS))
    back = sf.read_sample_ply(write(tmp_path, ply_bytes(s, cols)))
    assert np.array_equal(back["positions"], s["positions"])
    assert np.array_equal(back["groups"], s["groups"])


def test_off_round_trip_keeps_every_bit(tmp_path):
    sys.path.insert(0, TILES_DIR)
    try:
        from capscatter_tiles import files
    finally:
        sys.path.remove(TILES_DIR)
    rng = np.random.default_rng(3)
    v = rng.normal(size=(30, 3)) * 1e3 + 1e-7
    t = rng.integers(0, 30, size=(20, 3)).astype(np.int32)
    path = sf.write_atomic(str(tmp_path / "m.off"), sf.off_bytes(v, t))
    v2, t2 = files.read_off(path)
    assert v2.tobytes() == v.tobytes() and np.array_equal(t2, t)
    assert os.listdir(tmp_path) == ["m.off"]


def test_write_atomic_leaves_nothing_on_failure(tmp_path):
    with pytest.raises(OSError):
        sf.write_atomic(str(tmp_path / "missing" / "m.off"), b"OFF\n")
    target = tmp_path / "dir.off"
    target.mkdir()            # a folder in the way: the rename fails
    with pytest.raises(OSError):
        sf.write_atomic(str(target), b"OFF\n")
    assert sorted(os.listdir(tmp_path)) == ["dir.off"]


@pytest.mark.parametrize("damage, message", [
    (lambda b: b[:-5], "truncated"),
    (lambda b: b + b"\0" * 8, "data after the samples"),
    (lambda b: b"plx" + b[3:], "not a PLY"),
    (lambda b: b.replace(b"binary_little_endian", b"binary_big_endian"), "little-endian"),
    (lambda b: b.replace(b"property double u\n", b""), "lacks u"),
    (lambda b: b.replace(b"property int face", b"property double face"), "integer"),
    (lambda b: b[:b.index(b"end_header")], "no end_header"),
    (lambda b: b.replace(b"end_header\n", b""), "header is not ASCII"),
    (lambda b: b.replace(b"element vertex 4", b"element vertex -4"), "bad vertex count"),
    (lambda b: b.replace(b"element vertex 4", b"element face 4"), "'vertex'"),
    (lambda b: b.replace(b"property double x", b"property list uchar int x"), "unsupported"),
])
def test_malformed_files_are_refused(tmp_path, good, damage, message):
    _, _, s = good
    with pytest.raises(sf.SampleFileError, match=message):
        sf.read_sample_ply(write(tmp_path, damage(ply_bytes(s))))


def test_empty_and_missing_files_are_refused(tmp_path, good):
    _, _, s = good
    with pytest.raises(sf.SampleFileError, match="no samples"):
        sf.read_sample_ply(write(tmp_path, ply_bytes({k: a[:0] for k, a in s.items()})))
    with pytest.raises(sf.SampleFileError, match="cannot read"):
        sf.read_sample_ply(str(tmp_path / "nothing.ply"))


@pytest.mark.parametrize("key", ["positions", "normals", "weights", "capacities",
                                 "barycentric"])
def test_non_finite_values_are_refused(tmp_path, good, key):
    _, _, s = good
    s[key] = s[key].copy()
    s[key].reshape(len(s[key]), -1)[2, 0] = np.nan
    with pytest.raises(sf.SampleFileError, match="sample 2 has a non-finite"):
        sf.read_sample_ply(write(tmp_path, ply_bytes(s)))


def test_a_face_beyond_the_triangles_is_refused(good):
    v, t, s = good
    s["faces"][3] = 2
    with pytest.raises(sf.SampleFileError, match="triangle 2, but the surface has 2"):
        sf.check_on_surface(s, v, t, 2.0)
    s["faces"][3] = -1
    with pytest.raises(sf.SampleFileError, match="triangle -1"):
        sf.check_on_surface(s, v, t, 2.0)


def test_an_edited_mesh_is_refused(good):
    v, t, s = good
    sf.check_on_surface(s, v, t, 2.0)
    moved = v.copy()
    moved[2, 2] += 1e-3      # a vertex moved by 1e-3 of a size of about 2.2
    with pytest.raises(sf.SampleFileError, match="the mesh changed"):
        sf.check_on_surface(s, moved, t, 2.0)
    flipped = t[:, [0, 2, 1]]   # same triangles, another corner order: (u, v) mean other points
    with pytest.raises(sf.SampleFileError, match="the mesh changed"):
        sf.check_on_surface(s, v, flipped, 2.0)


def test_a_sample_outside_its_triangle_is_refused(good):
    v, t, s = good
    s["barycentric"][1] = [0.7, 0.6]
    with pytest.raises(sf.SampleFileError, match="outside its triangle"):
        sf.check_on_surface(s, v, t, 2.0)


def test_capacities_of_another_area_are_refused(good):
    v, t, s = good
    with pytest.raises(sf.SampleFileError, match="sum to 2, the surface's mass .density-weighted area. is 3"):
        sf.check_on_surface(s, v, t, 3.0)


def test_groups_must_match_the_given_groups(good):
    _, _, s = good
    with pytest.raises(sf.SampleFileError, match="group 1, but 1 group"):
        sf.check_groups(s, [1.0])
    with pytest.raises(sf.SampleFileError, match="group 2 holds 0 samples"):
        sf.check_groups(s, [1.0, 3.0, 1.0])
    with pytest.raises(sf.SampleFileError, match="group 0 holds 2 samples in the file, 3 were"):
        sf.check_groups(s, [1.0, 3.0], [3, None])
    with pytest.raises(sf.SampleFileError, match="does not match the relative capacities"):
        sf.check_groups(s, [1.0, 2.0])
    s["groups"] = s["groups"].copy()
    s["groups"][0] = -1
    with pytest.raises(sf.SampleFileError, match="group -1"):
        sf.check_groups(s, [1.0, 3.0])
