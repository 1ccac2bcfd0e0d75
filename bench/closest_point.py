"""closest_point.py -- closest points on triangles (vectorized) and a greedy surface projection.

closest_point_on_triangles follows Ericson, Real-Time Collision Detection, 5.1.5 (Voronoi
regions of the vertices, edges and face of the triangle), for arrays of queries and triangles.
project_walk projects points onto a mesh by a greedy walk: starting from a known face, it takes
the closest point among the faces sharing a vertex with the current face and moves there, until
the current face wins. This finds a local closest point, which is what a Lloyd step needs (the
centroid of a restricted cell lies next to the cell's own surface piece)."""
import numpy as np


def closest_point_on_triangles(p, a, b, c):
    """p, a, b, c: [..., 3]. Returns the closest points [..., 3] and squared distances [...]."""
    p, a, b, c = np.broadcast_arrays(*(np.asarray(x, float) for x in (p, a, b, c)))
    with np.errstate(divide="ignore", invalid="ignore"):
        ab, ac, ap = b - a, c - a, p - a
        d1 = (ab * ap).sum(-1)
        d2 = (ac * ap).sum(-1)
        bp = p - b
        d3 = (ab * bp).sum(-1)
        d4 = (ac * bp).sum(-1)
        cp = p - c
        d5 = (ab * cp).sum(-1)
        d6 = (ac * cp).sum(-1)
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        denom = va + vb + vc
        v_in = vb / denom
        w_in = vc / denom
        v_ab = d1 / (d1 - d3)
        w_ac = d2 / (d2 - d6)
        w_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        conds = [
            (d1 <= 0) & (d2 <= 0),
            (d3 >= 0) & (d4 <= d3),
            (vc <= 0) & (d1 >= 0) & (d3 <= 0),
            (d6 >= 0) & (d5 <= d6),
            (vb <= 0) & (d2 >= 0) & (d6 <= 0),
            (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0),
        ]
        choices = [
            a,
            b,
            a + v_ab[..., None] * ab,
            c,
            a + w_ac[..., None] * ac,
            b + w_bc[..., None] * (c - b),
        ]
        inside = a + v_in[..., None] * ab + w_in[..., None] * ac
        q = inside.copy()
        done = np.zeros(p.shape[:-1], dtype=bool)
        for cond, ch in zip(conds, choices):
            m = cond & ~done
            q[m] = ch[m]
            done |= cond
        d2q = ((q - p) ** 2).sum(-1)
        d2q[~np.isfinite(d2q)] = np.inf
    return q, d2q


class FaceRings:
    """For every face, the faces sharing a vertex with it (padded with -1)."""

    def __init__(self, F):
        nf = len(F)
        vf_v = F.ravel()
        vf_f = np.repeat(np.arange(nf), 3)
        order = np.argsort(vf_v, kind="stable")
        vf_v, vf_f = vf_v[order], vf_f[order]
        starts = np.searchsorted(vf_v, np.arange(F.max() + 2))
        rings = []
        for f in range(nf):
            s = set()
            for v in F[f]:
                s.update(vf_f[starts[v]:starts[v + 1]].tolist())
            rings.append(sorted(s))
        k = max(len(r) for r in rings)
        self.rings = np.full((nf, k), -1, dtype=np.int64)
        for f, r in enumerate(rings):
            self.rings[f, :len(r)] = r


def project_walk(V, F, rings, P, faces, max_steps=64):
    """Project points P [m,3] onto the mesh starting from faces [m]; returns (Q, faces)."""
    P = np.asarray(P, float)
    faces = np.asarray(faces, np.int64).copy()
    Q = P.copy()
    active = np.arange(len(P))
    for _ in range(max_steps):
        if len(active) == 0:
            break
        cand = rings.rings[faces[active]]  # [m,k]
        valid = cand >= 0
        cf = np.where(valid, cand, 0)
        a, b, c = V[F[cf, 0]], V[F[cf, 1]], V[F[cf, 2]]
        q, d2 = closest_point_on_triangles(P[active][:, None, :], a, b, c)
        d2[~valid] = np.inf
        best = d2.argmin(axis=1)
        newf = cf[np.arange(len(active)), best]
        Q[active] = q[np.arange(len(active)), best]
        moved = newf != faces[active]
        faces[active] = newf
        active = active[moved]
    return Q, faces
