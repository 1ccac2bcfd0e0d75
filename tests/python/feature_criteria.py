"""feature_criteria.py -- how well samples keep to feature curves, measured from the outside (the
tests and bench/feature_bench.py share it).

Given the mesh (V, F), its feature edges E (vertex pairs, from capscatter_feature_edges) and the
samples X [n] with their local spacings h [n] (h_i = sqrt(2 a_i / sqrt 3), a_i = t_i / rho_i the
area of a cell of mass t_i where the density is rho_i):
  * on-curve samples: distance to the nearest feature edge <= ON_CURVE x bbox diagonal;
  * max_curve_distance: the largest such distance (should be ~0: rounding);
  * crowding: samples not on a curve but closer than 0.3 local spacings to one;
  * spacing along each curve: the curves are the chains of feature edges between corners (a
    vertex ending a curve, joining 3+, or where a curve turns by more than 60 degrees, as the
    library defines them) or closed loops; the on-curve samples of a curve are ordered by arc
    length, a corner's sample counting for every curve it ends; the gaps between neighbours in
    units of the mean local spacing of the two. Curves shorter than 0.6 spacings cannot meet
    the [0.6, 1.6] criterion whatever the sampler does and are counted apart (short_curves)."""

import ctypes as C
import math
from collections import defaultdict

import numpy as np

ON_CURVE = 1e-9
CORNER_TURN_DEGREES = 60.0


def feature_edges(L, V, F, angle, boundary=False):
    """capscatter_feature_edges as an int array [m, 2]."""
    dp, ip = C.POINTER(C.c_double), C.POINTER(C.c_int32)
    L.capscatter_feature_edges.argtypes = [C.c_void_p, C.c_double, C.c_int32, C.POINTER(C.c_int64), ip]
    V = np.ascontiguousarray(V, np.float64)
    F = np.ascontiguousarray(F, np.int32)
    m = C.c_void_p()
    assert L.capscatter_mesh_create(V.ctypes.data_as(dp), len(V), F.ctypes.data_as(ip), len(F), None,
                                    C.byref(m)) == 0, L.capscatter_last_error()
    try:
        count = C.c_int64(0)
        assert L.capscatter_feature_edges(m, angle, int(boundary), C.byref(count), None) == 0
        E = np.zeros((count.value, 2), np.int32)
        assert L.capscatter_feature_edges(m, angle, int(boundary), C.byref(count), E.ctypes.data_as(ip)) == 0
    finally:
        L.capscatter_mesh_free(m)
    return E


def corners(V, E):
    """Corner vertices of the edge graph (module docstring)."""
    ends = defaultdict(list)
    for a, b in E:
        ends[a].append(b)
        ends[b].append(a)
    out = set()
    cos_turn = math.cos(math.radians(CORNER_TURN_DEGREES))
    for v, o in ends.items():
        if len(o) != 2:
            out.add(v)
            continue
        a, b = V[v] - V[o[0]], V[o[1]] - V[v]
        if not (np.dot(a, b) >= cos_turn * np.linalg.norm(a) * np.linalg.norm(b)):
            out.add(v)
    return out, ends


def curves(V, E):
    """The curves as vertex chains (closed loops repeat their first vertex at the end)."""
    cs, ends = corners(V, E)
    used = set()
    out = []

    def walk(start, nxt):
        chain = [start, nxt]
        used.add(frozenset((start, nxt)))
        while chain[-1] not in cs and chain[-1] != start:
            v = chain[-1]
            step = [w for w in ends[v] if frozenset((v, w)) not in used]
            if not step:
                break
            used.add(frozenset((v, step[0])))
            chain.append(step[0])
        return chain

    for c in sorted(cs):
        for w in ends[c]:
            if frozenset((c, w)) not in used:
                out.append(walk(c, w))
    for a, b in E:  # loops without a corner
        if frozenset((a, b)) not in used:
            out.append(walk(a, b))
    return out


def segment_distances(X, A, B):
    """For points X [n] and segments (A, B) [m]: (distance, segment index, parameter) of the
    nearest segment of each point."""
    D = B - A
    L2 = np.maximum((D * D).sum(1), 1e-300)
    best = np.full(len(X), np.inf)
    seg = np.zeros(len(X), int)
    par = np.zeros(len(X))
    for s in range(0, len(X), 256):
        P = X[s:s + 256, None, :]
        t = np.clip(((P - A[None]) * D[None]).sum(2) / L2[None], 0, 1)
        Q = A[None] + t[..., None] * D[None]
        d = np.linalg.norm(P - Q, axis=2)
        k = d.argmin(1)
        r = np.arange(len(k))
        best[s:s + 256], seg[s:s + 256], par[s:s + 256] = d[r, k], k, t[r, k]
    return best, seg, par


def measure(V, F, E, X, h):
    """The criteria of the module docstring as a dict."""
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    chains = curves(V, E)
    seg_curve, seg_start, A, B = [], [], [], []
    lengths = []
    for c, chain in enumerate(chains):
        s = 0.0
        for a, b in zip(chain[:-1], chain[1:]):
            A.append(V[a]), B.append(V[b]), seg_curve.append(c), seg_start.append(s)
            s += float(np.linalg.norm(V[b] - V[a]))
        lengths.append(s)
    A, B = np.array(A), np.array(B)
    dist, seg, par = segment_distances(X, A, B)
    on = dist <= ON_CURVE * diag
    crowding = int(((~on) & (dist < 0.3 * h)).sum())
    closest_off = float((dist[~on] / h[~on]).min()) if (~on).any() else math.inf
    seg_len = np.linalg.norm(B - A, axis=1)
    # Every on-curve sample by curve and arc length; a sample at a corner joins each curve it ends.
    at = defaultdict(list)
    for i in np.flatnonzero(on):
        k = seg[i]
        at[seg_curve[k]].append((seg_start[k] + par[i] * seg_len[k], i))
    for c, chain in enumerate(chains):
        if chain[0] == chain[-1] and len(at[c]) and chain[0] not in corners(V, E)[0]:
            continue
        for end, pos in ((chain[0], 0.0), (chain[-1], lengths[c])):
            j = np.flatnonzero(on & (np.linalg.norm(X - V[end], axis=1) <= ON_CURVE * diag))
            for i in j:
                if all(i != q for _, q in at[c]):
                    at[c].append((pos, i))
    ratios, short, worst = [], 0, []
    corner_set = corners(V, E)[0]
    corner_pts = np.array([V[c] for c in sorted(corner_set)]) if corner_set else np.zeros((0, 3))
    for c, chain in enumerate(chains):
        pts = sorted(at[c])
        hh = np.mean([h[i] for _, i in pts]) if pts else np.inf
        if lengths[c] < 0.6 * hh:
            short += 1
            continue
        for (s0, i0), (s1, i1) in zip(pts[:-1], pts[1:]):
            ratios.append((s1 - s0) / (0.5 * (h[i0] + h[i1])))
            if not 0.6 <= ratios[-1] <= 1.6:
                at_corner = any(np.linalg.norm(corner_pts - X[i], axis=1).min() <= ON_CURVE * diag
                                for i in (i0, i1)) if len(corner_pts) else False
                worst.append((round(ratios[-1], 3), c, round(lengths[c] / hh, 2), at_corner))
        if chain[0] == chain[-1] and len(pts) > 1:  # closed loop: the gap across the start
            ratios.append((lengths[c] - pts[-1][0] + pts[0][0]) / (0.5 * (h[pts[-1][1]] + h[pts[0][1]])))
    ratios = np.array(ratios) if ratios else np.array([math.nan])
    return dict(curves=len(chains), short_curves=short, on_curve_samples=int(on.sum()),
                max_curve_distance=float(dist[on].max() / diag) if on.any() else math.nan,
                crowding_samples=crowding, closest_off_curve=closest_off,
                gap_min=float(ratios.min()), gap_max=float(ratios.max()),
                gaps_outside=int(((ratios < 0.6) | (ratios > 1.6)).sum()), gaps=int(len(ratios)), outside=worst)
