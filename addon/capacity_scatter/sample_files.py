# SPDX-License-Identifier: GPL-2.0-or-later
"""Files of the round trip through the command-line sampler or the tiled runner (no bpy).

The add-on writes a surface as ASCII OFF (every vertex in the object's frame, one triangle a
face, so a sample's ``face`` is the add-on's own triangle index), `capscatter sample` or
`python -m capscatter_tiles` sample it elsewhere, and the add-on reads their output PLY
(binary little endian, vertex element with x y z nx ny nz weight capacity group face u v) back
as a result after checking that it belongs to the surface as it is now.
"""

import os

import numpy as np

# PLY property types (both spellings) as little-endian numpy types.
_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "<i2",
              "int16": "<i2", "ushort": "<u2", "uint16": "<u2", "int": "<i4", "int32": "<i4",
              "uint": "<u4", "uint32": "<u4", "float": "<f4", "float32": "<f4",
              "double": "<f8", "float64": "<f8"}
COLUMNS = ("x", "y", "z", "nx", "ny", "nz", "weight", "capacity", "group", "face", "u", "v")
_INTEGER_COLUMNS = ("group", "face")

# A sample's (face, u, v) must give its xyz within this fraction of the surface's bounding-box
# diagonal, and (u, v) must lie in the triangle within this barycentric slack.
POSITION_TOLERANCE = 1e-6
BARYCENTRIC_SLACK = 1e-9
# The capacities must sum to the surface's mass (its density-weighted area) within this
# fraction.
MASS_TOLERANCE = 1e-6


class SampleFileError(ValueError):
    """A file that is not a sample PLY of this surface (the message says why)."""


def off_bytes(vertices, triangles):
    """ASCII OFF of a triangle mesh, every coordinate with all its digits (repr of a double
    reads back to the same bits)."""
    v = np.asarray(vertices, np.float64).reshape(-1, 3)
    t = np.asarray(triangles, np.int64).reshape(-1, 3)
    lines = ["OFF", "%d %d 0" % (len(v), len(t))]
    lines += ["%r %r %r" % tuple(p) for p in v.tolist()]
    lines += ["3 %d %d %d" % tuple(f) for f in t.tolist()]
    return ("\n".join(lines) + "\n").encode("ascii")


def density_ply_bytes(vertices, triangles, density):
    """Binary little-endian PLY of a triangle mesh with a per-vertex ``density`` property
    (doubles), for `capscatter sample MESH.ply --density density`."""
    v = np.asarray(vertices, np.float64).reshape(-1, 3)
    t = np.asarray(triangles, np.int64).reshape(-1, 3)
    head = ["ply", "format binary_little_endian 1.0", "comment written by capacity_scatter",
            "element vertex %d" % len(v), "property double x", "property double y",
            "property double z", "property double density", "element face %d" % len(t),
            "property list uchar int vertex_indices", "end_header"]
    verts = np.empty(len(v), dtype=[("p", "<f8", 3), ("density", "<f8")])
    verts["p"] = v
    verts["density"] = np.asarray(density, np.float64)
    faces = np.empty(len(t), dtype=[("k", "u1"), ("i", "<i4", 3)])
    faces["k"] = 3
    faces["i"] = t
    return ("\n".join(head) + "\n").encode("ascii") + verts.tobytes() + faces.tobytes()


def replace_atomically(path, write, suffix=""):
    """Call ``write(tmp)`` for a temporary file in ``path``'s folder (named after it, ending in
    ``suffix``), then rename it over ``path``: a reader never sees a half-written file, and on
    failure nothing is left. Returns the absolute path. Raises OSError for a missing folder."""
    path = os.path.abspath(path)
    folder = os.path.dirname(path)
    if not os.path.isdir(folder):
        raise OSError("folder %s does not exist" % folder)
    tmp = os.path.join(folder, ".%s.tmp%d%s" % (os.path.basename(path), os.getpid(), suffix))
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def write_atomic(path, data):
    """Write bytes to ``path`` atomically (replace_atomically)."""
    def write(tmp):
        with open(tmp, "wb") as f:
            f.write(data)
    return replace_atomically(path, write)


def _header(f, path):
    """(count, numpy record dtype) of a binary little-endian PLY with one vertex element."""
    if f.readline().rstrip(b"\r\n") != b"ply":
        raise SampleFileError("%s: not a PLY file" % path)
    count, fields, fmt = None, [], None
    while True:
        line = f.readline()
        if not line:
            raise SampleFileError("%s: the PLY header has no end_header" % path)
        try:
            words = line.decode("ascii").split()
        except UnicodeDecodeError:
            raise SampleFileError("%s: the PLY header is not ASCII" % path) from None
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "end_header":
            break
        if words[0] == "format":
            fmt = words[1:2]
        elif words[0] == "element":
            if count is not None or len(words) != 3 or words[1] != "vertex":
                raise SampleFileError("%s: expected one element, 'vertex' (got '%s')"
                                      % (path, line.decode("ascii").strip()))
            try:
                count = int(words[2])
            except ValueError:
                count = -1
            if count < 0:
                raise SampleFileError("%s: bad vertex count '%s'" % (path, words[2]))
        elif words[0] == "property":
            if count is None or len(words) != 3 or words[1] not in _PLY_TYPES:
                raise SampleFileError("%s: unsupported property '%s'"
                                      % (path, line.decode("ascii").strip()))
            if words[2] in (n for n, _ in fields):
                raise SampleFileError("%s: property '%s' given twice" % (path, words[2]))
            fields.append((words[2], _PLY_TYPES[words[1]]))
        else:
            raise SampleFileError("%s: unexpected PLY header line '%s'"
                                  % (path, line.decode("ascii").strip()))
    if fmt != ["binary_little_endian"]:
        raise SampleFileError("%s: expected a binary little-endian PLY (as capscatter writes)"
                              % path)
    if count is None:
        raise SampleFileError("%s: the PLY has no vertex element" % path)
    missing = [c for c in COLUMNS if c not in (n for n, _ in fields)]
    if missing:
        raise SampleFileError("%s: the vertex element lacks %s (a `capscatter sample` output "
                              "has x y z nx ny nz weight capacity group face u v)"
                              % (path, " ".join(missing)))
    for name, t in fields:
        if name in _INTEGER_COLUMNS and np.dtype(t).kind not in "iu":
            raise SampleFileError("%s: property '%s' must be an integer" % (path, name))
    return count, np.dtype(fields)


def read_sample_ply(path):
    """The samples of a `capscatter sample` / capscatter_tiles PLY: dict(positions [n, 3],
    normals [n, 3], weights, capacities [n] float64; groups, faces [n] int64; barycentric
    [n, 2] float64). Raises SampleFileError when the file is not such a PLY, is truncated or
    longer, or holds a value that is not finite."""
    try:
        with open(path, "rb") as f:
            count, record = _header(f, path)
            data = f.read()
    except OSError as ex:
        raise SampleFileError("cannot read %s: %s" % (path, ex)) from None
    if len(data) != count * record.itemsize:
        raise SampleFileError("%s: %s (the header announces %d samples, %d bytes; the data has "
                              "%d bytes)" % (path, "truncated" if len(data) < count *
                                             record.itemsize else "data after the samples",
                                             count, count * record.itemsize, len(data)))
    rows = np.frombuffer(data, dtype=record, count=count)
    if count == 0:
        raise SampleFileError("%s: the PLY holds no samples" % path)
    col = {n: rows[n].astype(np.float64) for n in COLUMNS if n not in _INTEGER_COLUMNS}
    for name, values in col.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            raise SampleFileError("%s: sample %d has a non-finite %s" % (path, bad[0], name))
    return {"positions": np.stack([col["x"], col["y"], col["z"]], axis=1),
            "normals": np.stack([col["nx"], col["ny"], col["nz"]], axis=1),
            "weights": col["weight"], "capacities": col["capacity"],
            "groups": rows["group"].astype(np.int64), "faces": rows["face"].astype(np.int64),
            "barycentric": np.stack([col["u"], col["v"]], axis=1)}


def check_on_surface(samples, vertices, triangles, mass):
    """Raises SampleFileError unless every sample lies on the surface (vertices, triangles in
    the frame the file was written in; mass its density-weighted area): its face is one of the
    triangles, (u, v) lie in it and (1 - u - v) a + u b + v c is its xyz within
    POSITION_TOLERANCE of the bounding-box diagonal, and the capacities sum to the mass within
    MASS_TOLERANCE. A mesh edited since it was exported, or sampled with another density,
    fails one of these."""
    v = np.asarray(vertices, np.float64)
    t = np.asarray(triangles)
    faces = samples["faces"]
    bad = np.flatnonzero((faces < 0) | (faces >= len(t)))
    if len(bad):
        raise SampleFileError("sample %d lies on triangle %d, but the surface has %d triangles "
                              "(the mesh changed since it was exported?)"
                              % (bad[0], faces[bad[0]], len(t)))
    u, w = samples["barycentric"][:, 0], samples["barycentric"][:, 1]
    s = BARYCENTRIC_SLACK
    bad = np.flatnonzero((u < -s) | (w < -s) | (u + w > 1.0 + s))
    if len(bad):
        raise SampleFileError("sample %d has (u, v) = (%r, %r), outside its triangle"
                              % (bad[0], u[bad[0]], w[bad[0]]))
    tri = t[faces]
    p = ((1.0 - u - w)[:, None] * v[tri[:, 0]] + u[:, None] * v[tri[:, 1]]
         + w[:, None] * v[tri[:, 2]])
    off = np.linalg.norm(p - samples["positions"], axis=1)
    diagonal = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    worst = int(np.argmax(off))
    if off[worst] > POSITION_TOLERANCE * diagonal:
        raise SampleFileError("sample %d is %.3g away from the point its triangle %d and (u, v) "
                              "give (more than %g of the surface's size %.3g): the mesh changed "
                              "since it was exported" % (worst, off[worst], faces[worst],
                                                         POSITION_TOLERANCE, diagonal))
    total = float(samples["capacities"].sum())
    if abs(total - mass) > MASS_TOLERANCE * mass:
        raise SampleFileError("the capacities sum to %.9g, the surface's mass (density-weighted "
                              "area) is %.9g (sampled with another density, or on another "
                              "mesh?)" % (total, mass))


def check_groups(samples, capacities, counts=None):
    """Raises SampleFileError unless the samples' groups are those given: each group index in
    [0, len(capacities)), each group holding at least one sample (``counts[k]`` exactly, when
    not None), and every sample's capacity its group's relative capacity times one common
    factor (t_i = T_k c, relative error 1e-9). Returns the count of each group."""
    groups = samples["groups"]
    n_groups = len(capacities)
    bad = np.flatnonzero((groups < 0) | (groups >= n_groups))
    if len(bad):
        raise SampleFileError("sample %d is in group %d, but %d group(s) were given"
                              % (bad[0], groups[bad[0]], n_groups))
    have = np.bincount(groups, minlength=n_groups)
    for k in range(n_groups):
        want = None if counts is None else counts[k]
        if have[k] == 0 or (want is not None and have[k] != want):
            raise SampleFileError("group %d holds %d samples in the file, %s" % (
                k, have[k], "it needs at least 1" if want is None else "%d were given" % want))
    factor = samples["capacities"] / np.asarray(capacities, np.float64)[groups]
    c = float(np.median(factor))
    worst = int(np.argmax(np.abs(factor - c)))
    if not c > 0.0 or abs(factor[worst] - c) > 1e-9 * c:
        raise SampleFileError("sample %d (group %d) has capacity %r, which does not match the "
                              "relative capacities %s of the given groups"
                              % (worst, groups[worst], samples["capacities"][worst],
                                 list(capacities)))
    return [int(x) for x in have]
