# SPDX-License-Identifier: GPL-2.0-or-later
"""Files of the tiled runner: the mesh it reads (OFF, ASCII) and the PLY it writes, the format
of `capscatter sample -o` (binary little endian, the same header and columns)."""

import os

import numpy as np

SAMPLE_COLUMNS = (("x", "double"), ("y", "double"), ("z", "double"), ("nx", "double"),
                  ("ny", "double"), ("nz", "double"), ("weight", "double"),
                  ("capacity", "double"), ("group", "int"), ("face", "int"), ("u", "double"),
                  ("v", "double"))


def read_off(path):
    """(vertices [n, 3], triangles [m, 3]) of an ASCII OFF file; polygons are fanned."""
    with open(path, "r", encoding="ascii") as f:
        words = [w for line in f for w in line.split("#", 1)[0].split()]
    if not words or words[0] != "OFF":
        raise ValueError("%s: not an ASCII OFF file" % path)
    try:
        nv, nf = int(words[1]), int(words[2])
        at = 4
        vertices = np.array(words[at:at + 3 * nv], dtype=np.float64).reshape(nv, 3)
        at += 3 * nv
        tris = []
        for _ in range(nf):
            k = int(words[at])
            face = [int(x) for x in words[at + 1:at + 1 + k]]
            if k < 3 or len(face) != k:
                raise ValueError("a face needs at least 3 vertices")
            tris.extend((face[0], face[i], face[i + 1]) for i in range(1, k - 1))
            at += 1 + k
    except (IndexError, ValueError) as ex:
        raise ValueError("%s: malformed OFF (%s)" % (path, ex)) from None
    return vertices, np.array(tris, dtype=np.int32).reshape(-1, 3)


def sample_ply_bytes(result):
    """The PLY bytes of a TiledResult."""
    n = len(result.positions)
    header = ["ply", "format binary_little_endian 1.0", "comment written by capscatter",
              "element vertex %d" % n]
    header += ["property %s %s" % (t, name) for name, t in SAMPLE_COLUMNS]
    header.append("end_header")
    record = np.dtype([(name, "<f8" if t == "double" else "<i4") for name, t in SAMPLE_COLUMNS])
    rows = np.empty(n, dtype=record)
    for k, name in enumerate("xyz"):
        rows[name] = result.positions[:, k]
        rows["n" + name] = result.normals[:, k]
    rows["weight"] = result.weights
    rows["capacity"] = result.capacities
    rows["group"] = result.groups
    rows["face"] = result.faces
    rows["u"] = result.barycentric[:, 0]
    rows["v"] = result.barycentric[:, 1]
    return ("\n".join(header) + "\n").encode("ascii") + rows.tobytes()


def write_atomic(path, data):
    """Write bytes to path through a temporary file in the same folder, then rename."""
    tmp = path + ".tmp-capscatter"
    try:
        with open(tmp, "wb") as f:
            f.write(data)
    except OSError:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    os.replace(tmp, path)
