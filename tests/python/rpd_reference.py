"""rpd_reference.py -- an independent, exact restricted power diagram (RPD) in numpy.

This module is the project's *reference evaluator*: it shares no code, no algorithm and no data
structure with the C++ engine (native/src/diagram/restricted_power_diagram.cpp), so that agreement
between the two is evidence of correctness. It is deliberately simple and brute force:

  for every triangle t of the mesh
    for every site i that may own a piece of t (cheap, conservative pruning, see below)
      clip t by the bisector half-spaces  |p - x_i|^2 - w_i <= |p - x_j|^2 - w_j  of ALL j != i
      integrate the linear per-vertex density exactly over the clipped convex polygon.

No regular triangulation, no flood fill, no neighbour lists.

Implementation notes
--------------------
* Power distance D_i(p) = |p - x_i|^2 - w_i. The difference h_ij(p) = D_i(p) - D_j(p) is affine
  in p:  h_ij(p) = 2 (p - v0) . (x_j - x_i) + (D_i(v0) - D_j(v0)),  v0 a vertex of the triangle
  (taking v0 as origin limits cancellation). Cell i in t is {p in t : h_ij(p) <= 0 for all j}.
* Pruning of candidate sites (vectorized over sites and triangles): because h_ij is affine, if
  h_ij > 0 at the three vertices of t then h_ij > 0 on all of t and cell i misses t (up to a set
  of measure zero). We test i against the owners (argmin of D) of 7 probe points of t (vertices,
  edge midpoints, centroid); argmin over the linear interpolation of the vertex values of D is
  exact, because D_i = |p|^2 + (affine in p) and |p|^2 is common to all sites. The pruning is
  only a shortcut: a surviving candidate is still clipped by all other sites.
* Clipping: for a candidate, keep the set of half-spaces that are violated at some vertex of the
  current polygon (one that holds at every vertex of a convex polygon holds on all of it, and
  the polygon only shrinks, so a dropped half-space never comes back). Repeatedly clip by the
  most violated one (Sutherland-Hodgman, `inside` = h <= 0) until none is violated or the
  polygon is empty. Every polygon edge carries a label: the site j whose bisector produced it,
  or -1 for a piece of the triangle's own boundary.
* Integration over the polygon, fanned from its first vertex into triangles (a, b, c), area A,
  density values (ra, rb, rc) (density is linear, so interpolating it at the clip points is
  exact):  mass = A (ra + rb + rc) / 3,
           first moment = A / 12 ((ra + rb + rc)(a + b + c) + ra a + rb b + rc c)
  (from  int lambda_i lambda_j dA = A (1 + delta_ij) / 12),  and the energy
  int rho |p - x_i|^2 dA (a cubic) with the 7-point degree-5 Dunavant/Radon rule, exact here.
* Shared boundaries and valence: an edge of cell i labelled j (a bisector piece) adds its
  length to pair (i, j) and to the Hessian coupling of the paper's Theorem 6,
  c_ij += (integral of rho along the piece) / (2 |x_j - x_i projected onto the plane of t|).
  A bisector can also coincide with a triangle edge (constructed inputs: lattices on planar
  meshes). Then neither side is clipped by the other, so edges labelled -1 are tested for a
  tie: every site j with h_ij = 0 (to rounding) at both ends of the edge shares that piece
  (length only, no coupling: the mass is not differentiable there). Lengths are accumulated
  per unordered pair on each side (the smaller index's copy is reported); a pair counts once for the valence however many pieces
  (triangles, sides) it has. Valence of i = number of j whose total shared length exceeds
  `length_tol` (default 1e-12 times the mean sample spacing: cells meeting only at a point do
  not count).
* Exactness: everything is closed form; the results differ from exact arithmetic only by
  floating-point rounding. Ties of more than two sites along one segment (e.g. sites that are
  mirror images through a planar mesh) are not resolved; duplicate sites both get a full cell.

Also here: an OFF/PLY mesh reader (density separately, or a PLY vertex property) and a small
ASCII/binary PLY point reader/writer, so tests never depend on the C++ I/O code.
"""

from __future__ import annotations

import math
import sys

import numpy as np

__all__ = [
    "reference_rpd",
    "read_off",
    "read_mesh",
    "read_ply",
    "write_ply_points",
    "read_ply_points",
    "read_xyz",
    "mesh_area",
    "mesh_mass",
]

# 7-point degree-5 rule on the reference triangle (barycentric coordinates, weights sum to 1).
_S15 = math.sqrt(15.0)
_A1, _A2 = (6.0 - _S15) / 21.0, (6.0 + _S15) / 21.0
_W0, _W1, _W2 = 9.0 / 40.0, (155.0 - _S15) / 1200.0, (155.0 + _S15) / 1200.0
_QUAD_BARY = np.array(
    [
        [1 / 3, 1 / 3, 1 / 3],
        [_A1, _A1, 1 - 2 * _A1],
        [_A1, 1 - 2 * _A1, _A1],
        [1 - 2 * _A1, _A1, _A1],
        [_A2, _A2, 1 - 2 * _A2],
        [_A2, 1 - 2 * _A2, _A2],
        [1 - 2 * _A2, _A2, _A2],
    ]
)
_QUAD_W = np.array([_W0, _W1, _W1, _W1, _W2, _W2, _W2])

# Probe points for pruning: vertices, edge midpoints, centroid (barycentric).
_PROBES = np.array(
    [
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [0.5, 0.5, 0],
        [0, 0.5, 0.5],
        [0.5, 0, 0.5],
        [1 / 3, 1 / 3, 1 / 3],
    ]
)


# ------------------------------------------------------------------------------------------------
# Mesh helpers
# ------------------------------------------------------------------------------------------------
def _face_areas(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def mesh_area(V, F):
    """Total area of a triangle mesh V [nv,3], F [nf,3]."""
    return float(_face_areas(np.asarray(V, float), np.asarray(F, np.int64)).sum())


def mesh_mass(V, F, rho=None):
    """Integral of the piecewise-linear density rho [nv] (None: 1) over the mesh."""
    V = np.asarray(V, float)
    F = np.asarray(F, np.int64)
    A = _face_areas(V, F)
    if rho is None:
        return float(A.sum())
    rho = np.asarray(rho, float)
    return float((A * rho[F].sum(axis=1) / 3.0).sum())


# ------------------------------------------------------------------------------------------------
# Clipping and integration of one convex polygon
# ------------------------------------------------------------------------------------------------
def _clip(P, R, L, h, j):
    """Clip polygon (P [k,3], density R [k], edge labels L [k]: edge P[k] -> P[k+1]) by the
    half-space h <= 0 (h [k] values at the vertices); the new edge gets label j."""
    k = len(P)
    outP, outR, outL = [], [], []
    for a in range(k):
        b = (a + 1) % k
        ha, hb = h[a], h[b]
        if ha <= 0:
            if hb > 0 and ha == 0:
                outP.append(P[a]); outR.append(R[a]); outL.append(j)
            else:
                outP.append(P[a]); outR.append(R[a]); outL.append(L[a])
            if ha < 0 and hb > 0:
                t = ha / (ha - hb)
                outP.append(P[a] + t * (P[b] - P[a]))
                outR.append(R[a] + t * (R[b] - R[a]))
                outL.append(j)
        elif hb < 0:  # a outside, b strictly inside: entering point, continues along edge a->b
            t = ha / (ha - hb)
            outP.append(P[a] + t * (P[b] - P[a]))
            outR.append(R[a] + t * (R[b] - R[a]))
            outL.append(L[a])
    if len(outP) < 3:
        return None, None, None
    return np.array(outP), np.array(outR), np.array(outL, dtype=np.int64)


def _integrate(P, R, x):
    """Exact area, mass, first moment and energy int rho |p - x|^2 of a convex polygon."""
    a = P[0]
    b = P[1:-1]
    c = P[2:]
    ra = R[0]
    rb = R[1:-1]
    rc = R[2:]
    A = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    area = A.sum()
    rs = ra + rb + rc
    mass = (A * rs).sum() / 3.0
    moment = ((A * rs)[:, None] * (a + b + c) + A[:, None] * (ra * a + rb[:, None] * b + rc[:, None] * c)).sum(axis=0) / 12.0
    # energy: quadrature points q = l0 a + l1 b + l2 c, density likewise.
    l0 = _QUAD_BARY[:, 0][None, :, None]
    l1 = _QUAD_BARY[:, 1][None, :, None]
    l2 = _QUAD_BARY[:, 2][None, :, None]
    q = l0 * a[None, None, :] + l1 * b[:, None, :] + l2 * c[:, None, :]  # [m, 7, 3]
    rq = (
        _QUAD_BARY[:, 0][None, :] * ra
        + _QUAD_BARY[:, 1][None, :] * rb[:, None]
        + _QUAD_BARY[:, 2][None, :] * rc[:, None]
    )
    d2 = ((q - x) ** 2).sum(axis=2)
    energy = (A * (rq * d2 * _QUAD_W[None, :]).sum(axis=1)).sum()
    return area, mass, moment, energy


# ------------------------------------------------------------------------------------------------
# The reference RPD
# ------------------------------------------------------------------------------------------------
def reference_rpd(V, F, rho, sites, weights=None, length_tol=None, chunk_budget=2_000_000):
    """Exact restricted power diagram of weighted sites on a triangle mesh.

    Inputs
      V [nv,3] float vertices, F [nf,3] int triangles, rho [nv] density >= 0 or None (1),
      sites [n,3], weights [n] or None (0: restricted Voronoi diagram).
    Returns a dict
      mass [n], moment [n,3], centroid [n,3] (site itself for an empty cell), energy [n]
      (int rho |p - x_i|^2 over cell i), area [n], valence [n] int,
      pairs [m,2] (i < j, sorted) with boundary_length [m] (total shared length on the surface)
      and coupling [m] (Theorem 6 Hessian coupling c_ij, bisector pieces only).
    """
    V = np.ascontiguousarray(V, dtype=float)
    F = np.ascontiguousarray(F, dtype=np.int64)
    X = np.ascontiguousarray(sites, dtype=float).reshape(-1, 3)
    n = len(X)
    W = np.zeros(n) if weights is None else np.ascontiguousarray(weights, dtype=float).reshape(n)
    R = np.ones(len(V)) if rho is None else np.ascontiguousarray(rho, dtype=float).reshape(len(V))
    if F.ndim != 2 or F.shape[1] != 3:
        raise ValueError("F must be [nf, 3]")

    mass = np.zeros(n)
    area = np.zeros(n)
    moment = np.zeros((n, 3))
    energy = np.zeros(n)
    pair_len = {}   # (i, j) i<j -> total length seen from cell i (the smaller index)
    pair_len_other = {}  # ... seen from cell j (the larger index)
    pair_cpl = {}   # (i, j) i<j -> coupling, from the smaller index's side
    pair_cpl_other = {}  # from the larger index's side (used only if the smaller side has none)

    total_area = mesh_area(V, F)
    if length_tol is None:
        length_tol = 1e-12 * math.sqrt(max(total_area, 1e-300) / max(n, 1))

    FA = _face_areas(V, F)
    nf = len(F)
    chunk = max(1, int(chunk_budget // max(3 * n, 1)))
    for t0 in range(0, nf, chunk):
        t1 = min(nf, t0 + chunk)
        Vt = V[F[t0:t1]]  # [c,3,3]
        D = ((Vt[:, :, None, :] - X[None, None, :, :]) ** 2).sum(axis=3) - W[None, None, :]  # [c,3,n]
        Dp = np.einsum("pk,ckn->cpn", _PROBES, D)  # [c,7,n]
        owners = Dp.argmin(axis=2)  # [c,7]
        cidx = np.arange(t1 - t0)
        empty = np.zeros((t1 - t0, n), dtype=bool)
        for s in range(len(_PROBES)):
            Dj = D[cidx, :, owners[:, s]]  # [c,3]
            empty |= (D - Dj[:, :, None] > 0).all(axis=1)
        for lt in range(t1 - t0):
            t = t0 + lt
            if FA[t] <= 0:
                continue  # a zero-area triangle carries no mass and no boundary of positive length
            tri = Vt[lt]
            v0 = tri[0]
            nrm = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            nrm = nrm / np.linalg.norm(nrm)
            diam = max(np.linalg.norm(tri[1] - tri[0]), np.linalg.norm(tri[2] - tri[1]), np.linalg.norm(tri[0] - tri[2]))
            Dt = D[lt]  # [3,n]
            Rt = R[F[t]]
            for i in np.nonzero(~empty[lt])[0]:
                # h_ij at the triangle vertices, all j
                Hv = Dt[:, i : i + 1] - Dt  # [3,n]
                act = np.nonzero(Hv.max(axis=0) > 0)[0]
                act = act[act != i]
                P = tri.copy()
                Rp = Rt.copy()
                L = np.array([-1, -1, -1], dtype=np.int64)
                if len(act):
                    A_ = 2.0 * (X[act] - X[i])  # [m,3]
                    C_ = Dt[0, i] - Dt[0, act]  # [m]
                    while True:
                        H = (P - v0) @ A_.T + C_  # [k,m]
                        viol = H.max(axis=0)
                        keep = viol > 0
                        if not keep.any():
                            break
                        if not keep.all():
                            act, A_, C_, H, viol = act[keep], A_[keep], C_[keep], H[:, keep], viol[keep]
                        s = int(np.argmax(viol))
                        if H[:, s].min() >= 0:
                            P = None
                            break
                        P, Rp, L = _clip(P, Rp, L, H[:, s], int(act[s]))
                        if P is None:
                            break
                        act, A_, C_ = np.delete(act, s), np.delete(A_, s, axis=0), np.delete(C_, s)
                        if len(act) == 0:
                            break
                if P is None:
                    continue
                a_, m_, mo_, e_ = _integrate(P, Rp, X[i])
                if a_ <= 0:
                    continue
                area[i] += a_
                mass[i] += m_
                moment[i] += mo_
                energy[i] += e_
                # shared boundaries
                k = len(P)
                Pn = np.roll(P, -1, axis=0)
                Rn = np.roll(Rp, -1)
                lens = np.linalg.norm(Pn - P, axis=1)
                for e in range(k):
                    if lens[e] <= 0:
                        continue
                    j = int(L[e])
                    if j >= 0:
                        key = (min(i, j), max(i, j))
                        side = pair_len if i < j else pair_len_other
                        side[key] = side.get(key, 0.0) + lens[e]
                        d = X[j] - X[i]
                        dp = d - nrm * np.dot(nrm, d)
                        c = lens[e] * 0.5 * (Rp[e] + Rn[e]) / (2.0 * np.linalg.norm(dp))
                        target = pair_cpl if i < j else pair_cpl_other
                        target[key] = target.get(key, 0.0) + c
                    else:
                        # tie test along a triangle edge
                        ends = np.stack([P[e], Pn[e]]) - v0
                        Hall = ends @ (2.0 * (X - X[i])).T + (Dt[0, i] - Dt[0])  # [2,n]
                        scale = 1e-9 * (2.0 * np.linalg.norm(X - X[i], axis=1) * diam + np.abs(Dt[0, i]) + np.abs(Dt[0]) + 1e-300)
                        tie = np.nonzero((np.abs(Hall) <= scale).all(axis=0))[0]
                        for j in tie:
                            j = int(j)
                            if j == i:
                                continue
                            key = (min(i, j), max(i, j))
                            side = pair_len if i < j else pair_len_other
                            side[key] = side.get(key, 0.0) + lens[e]

    centroid = X.copy()
    nz = mass > 0
    centroid[nz] = moment[nz] / mass[nz, None]
    keys = sorted(set(pair_len) | set(pair_len_other))
    pairs = np.array(keys, dtype=np.int64).reshape(-1, 2)
    # each side integrates its own copy of the boundary; report the smaller index's copy
    blen = np.array([pair_len[k] if pair_len.get(k, 0.0) > 0 else pair_len_other[k] for k in keys])
    cpl = np.array([pair_cpl.get(k, pair_cpl_other.get(k, 0.0)) for k in keys])
    valence = np.zeros(n, dtype=np.int64)
    for (i, j) in keys:
        if max(pair_len.get((i, j), 0.0), pair_len_other.get((i, j), 0.0)) > length_tol:
            valence[i] += 1
            valence[j] += 1
    return dict(
        mass=mass,
        area=area,
        moment=moment,
        centroid=centroid,
        energy=energy,
        valence=valence,
        pairs=pairs,
        boundary_length=blen,
        coupling=cpl,
    )


# ------------------------------------------------------------------------------------------------
# Metrics computed from the reference (for comparisons with `capscatter metrics`)
# ------------------------------------------------------------------------------------------------
def nearest_neighbour_distances(X):
    """Exact Euclidean nearest-neighbour distance of every point (brute force in blocks)."""
    X = np.asarray(X, float)
    n = len(X)
    out = np.empty(n)
    sq = (X ** 2).sum(axis=1)
    for b0 in range(0, n, 1024):
        b1 = min(n, b0 + 1024)
        d2 = ((X[b0:b1, None, :] - X[None, :, :]) ** 2).sum(axis=2)
        d2[np.arange(b1 - b0), np.arange(b0, b1)] = np.inf
        out[b0:b1] = np.sqrt(d2.min(axis=1))
    del sq
    return out


def reference_metrics(V, F, rho, sites, weights=None, targets=None):
    """The quality metrics of issue 5 from the reference RPD (same definitions as the C ABI)."""
    r = reference_rpd(V, F, rho, sites, weights)
    X = np.asarray(sites, float).reshape(-1, 3)
    n = len(X)
    M = mesh_mass(V, F, rho)
    A = mesh_area(V, F)
    t = np.full(n, M / n) if targets is None else np.asarray(targets, float)
    rel = (r["mass"] - t) / t
    nonempty = r["mass"] > 0
    hist = {}
    for v in r["valence"][nonempty]:
        hist[str(int(min(v, 15)))] = hist.get(str(int(min(v, 15))), 0) + 1
    ne = int(nonempty.sum())
    spacing = math.sqrt(2.0 * A / (math.sqrt(3.0) * n))
    nn = nearest_neighbour_distances(X) if n > 1 else np.array([0.0])
    return dict(
        n=n,
        empty_cells=int(n - ne),
        max_rel_capacity_error=float(np.abs(rel).max()),
        rms_rel_capacity_error=float(np.sqrt((rel ** 2).mean())),
        capacity_variance=float(np.sqrt(((r["mass"] - t) ** 2).mean()) / M),
        valence_percent={k: 100.0 * v / ne for k, v in sorted(hist.items(), key=lambda kv: int(kv[0]))},
        valence_histogram={k: v for k, v in hist.items()},
        delta_min=float(nn.min() / spacing),
        delta_avg=float(nn.mean() / spacing),
        rpd=r,
    )


# ------------------------------------------------------------------------------------------------
# I/O: OFF, PLY (ASCII / binary, scalar and list properties), .xyz
# ------------------------------------------------------------------------------------------------
def _off_tokens(path):
    with open(path, "r", encoding="latin-1") as f:
        for line in f:
            line = line.split("#", 1)[0]
            for tok in line.split():
                yield tok


def read_off(path):
    """Read an OFF mesh. Returns (V [nv,3], F [nf,3]); polygons fan-triangulated (v0, vk, vk+1)
    in file order."""
    toks = _off_tokens(path)
    head = next(toks)
    if not head.endswith("OFF"):
        raise ValueError(f"{path}: not an OFF file")
    if head != "OFF":
        raise ValueError(f"{path}: only plain OFF is supported, got {head}")
    nv, nf = int(next(toks)), int(next(toks))
    next(toks)  # edges
    V = np.array([float(next(toks)) for _ in range(3 * nv)]).reshape(nv, 3)
    tris = []
    for _ in range(nf):
        k = int(next(toks))
        idx = [int(next(toks)) for _ in range(k)]
        for m in range(1, k - 1):
            tris.append((idx[0], idx[m], idx[m + 1]))
        # optional colour after indices is not supported: CGAL's data has none
    return V, np.array(tris, dtype=np.int64).reshape(-1, 3)


_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


def read_ply(path):
    """Read a PLY file. Returns {element name: {property name: array or list of arrays}}.
    Scalar properties become 1-D arrays; list properties become lists of int/float arrays."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError(f"{path}: not a PLY file")
    nl = data.find(b"\n", end)
    header = data[:end].decode("latin-1").splitlines()
    body = data[nl + 1 :]
    fmt = None
    elements = []
    for line in header[1:]:
        w = line.split()
        if not w or w[0] in ("comment", "obj_info"):
            continue
        if w[0] == "format":
            fmt = w[1]
        elif w[0] == "element":
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property":
            if w[1] == "list":
                elements[-1][2].append((w[4], "list", _PLY_TYPES[w[2]], _PLY_TYPES[w[3]]))
            else:
                elements[-1][2].append((w[2], "scalar", _PLY_TYPES[w[1]], None))
    out = {}
    if fmt == "ascii":
        toks = body.split()
        pos = 0
        for name, count, props in elements:
            cols = {p[0]: [] for p in props}
            for _ in range(count):
                for pname, kind, t1, t2 in props:
                    if kind == "scalar":
                        cols[pname].append(float(toks[pos])); pos += 1
                    else:
                        k = int(float(toks[pos])); pos += 1
                        cols[pname].append(np.array([float(x) for x in toks[pos : pos + k]]))
                        pos += k
            out[name] = {k: (np.array(v) if props[[p[0] for p in props].index(k)][1] == "scalar" else v) for k, v in cols.items()}
        return out
    if fmt not in ("binary_little_endian", "binary_big_endian"):
        raise ValueError(f"{path}: unsupported PLY format {fmt}")
    bo = "<" if fmt == "binary_little_endian" else ">"
    pos = 0
    for name, count, props in elements:
        if all(p[1] == "scalar" for p in props):
            dt = np.dtype([(p[0], bo + p[2]) for p in props])
            arr = np.frombuffer(body, dtype=dt, count=count, offset=pos)
            pos += dt.itemsize * count
            out[name] = {p[0]: arr[p[0]].astype(float) for p in props}
            continue
        cols = {p[0]: [] for p in props}
        for _ in range(count):
            for pname, kind, t1, t2 in props:
                if kind == "scalar":
                    dt = np.dtype(bo + t1)
                    cols[pname].append(float(np.frombuffer(body, dt, 1, pos)[0])); pos += dt.itemsize
                else:
                    dc = np.dtype(bo + t1)
                    k = int(np.frombuffer(body, dc, 1, pos)[0]); pos += dc.itemsize
                    de = np.dtype(bo + t2)
                    cols[pname].append(np.frombuffer(body, de, k, pos).astype(np.int64 if de.kind in "iu" else float))
                    pos += de.itemsize * k
        out[name] = {k: (np.array(v) if props[[p[0] for p in props].index(k)][1] == "scalar" else v) for k, v in cols.items()}
    return out


def read_mesh(path, density_property=None):
    """Read an OFF or PLY triangle mesh. Returns (V, F, rho or None); rho from a PLY vertex
    property when density_property is given."""
    if path.lower().endswith(".off"):
        if density_property:
            raise ValueError("OFF files carry no density property")
        V, F = read_off(path)
        return V, F, None
    if path.lower().endswith(".ply"):
        d = read_ply(path)
        v = d["vertex"]
        V = np.stack([v["x"], v["y"], v["z"]], axis=1)
        key = "vertex_indices" if "vertex_indices" in d["face"] else "vertex_index"
        tris = []
        for idx in d["face"][key]:
            idx = [int(x) for x in idx]
            for m in range(1, len(idx) - 1):
                tris.append((idx[0], idx[m], idx[m + 1]))
        rho = None
        if density_property:
            rho = np.asarray(v[density_property], float)
        return V, np.array(tris, dtype=np.int64).reshape(-1, 3), rho
    raise ValueError(f"{path}: unsupported mesh format (OFF or PLY)")


def write_ply_points(path, columns, binary=True, faces=None):
    """Write a PLY with a vertex element: columns is a list of (name, type, values) with type in
    double/float/int/uchar. faces (optional, [nf,3] ints) adds a face element (for meshes)."""
    names = [c[0] for c in columns]
    types = [c[1] for c in columns]
    vals = [np.asarray(c[2]) for c in columns]
    count = len(vals[0]) if vals else 0
    hdr = ["ply", "format " + ("binary_little_endian 1.0" if binary else "ascii 1.0"),
           f"element vertex {count}"]
    hdr += [f"property {t} {nm}" for nm, t in zip(names, types)]
    if faces is not None:
        faces = np.asarray(faces, dtype=np.int32).reshape(-1, 3)
        hdr += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    hdr.append("end_header")
    with open(path, "wb") as f:
        f.write(("\n".join(hdr) + "\n").encode())
        if binary:
            dt = np.dtype([(nm, "<" + _PLY_TYPES[t]) for nm, t in zip(names, types)])
            arr = np.zeros(count, dtype=dt)
            for nm, v in zip(names, vals):
                arr[nm] = v
            f.write(arr.tobytes())
            if faces is not None:
                fd = np.dtype([("k", "u1"), ("i", "<i4", 3)])
                fa = np.zeros(len(faces), dtype=fd)
                fa["k"] = 3
                fa["i"] = faces
                f.write(fa.tobytes())
        else:
            for r in range(count):
                f.write((" ".join(repr(float(v[r])) if t in ("double", "float") else str(int(v[r]))
                                  for v, t in zip(vals, types)) + "\n").encode())
            if faces is not None:
                for tri in faces:
                    f.write(f"3 {tri[0]} {tri[1]} {tri[2]}\n".encode())


def read_ply_points(path):
    """Vertex columns of a PLY point set as {name: float array}."""
    return read_ply(path)["vertex"]


def read_xyz(path):
    """Plain text points, one `x y z` per line (extra columns ignored, '#' comments)."""
    pts = []
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].split()
            if line:
                pts.append([float(x) for x in line[:3]])
    return np.array(pts, dtype=float).reshape(-1, 3)


if __name__ == "__main__":  # tiny CLI: python3 rpd_reference.py MESH.off SITES.ply
    Vm, Fm, rhom = read_mesh(sys.argv[1])
    pts = read_ply_points(sys.argv[2])
    S = np.stack([pts["x"], pts["y"], pts["z"]], axis=1)
    Wt = pts.get("weight")
    res = reference_rpd(Vm, Fm, rhom, S, Wt)
    for i in range(len(S)):
        print(i, repr(res["mass"][i]), *res["centroid"][i], res["valence"][i])
