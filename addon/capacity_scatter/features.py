# SPDX-License-Identifier: GPL-2.0-or-later
"""Feature-preserving sampling (paper section 5, "Feature Preserving"): which mesh edges are
feature curves, their parameters defined once for the panel, the API and the CLI, and the
curves carried over to the mesh the sampler sees (no bpy).

A scatter that keeps its samples on features takes, on each surface, the union of
  sharp     the edges marked Sharp (Blender's ``sharp_edge`` edge attribute, or
            ``MeshEdge.use_edge_sharp`` where that attribute does not exist) of the evaluated
            mesh, those that are edges of its faces;
  angle     the edges whose two triangles' normals differ by more than ``angle`` degrees, and
            every non-manifold edge (capscatter_feature_edges; FEATURE_ANGLE is its domain);
  boundary  the open-boundary edges (one face).
The library (capscatter_sample_features) keeps the samples whose cells a curve crosses on it
and pins one sample to every corner (a curve's end, a junction of three or more, a turn by
more than 60 degrees); corners closer than a spacing to one with more feature edges share
its sample, and a curve shorter than 2 spacings between two such corners is not kept.

The sampler's mesh is the surface's triangulation, then possibly derived from it: vertices
copied where a per-corner density differs (capscatter_split_corners) and triangles refined
near an exclusion zone (capscatter_exclusion_refine). ``derived_edges`` carries the curves
over, edge piece by edge piece, from each derived triangle's parent and its corners'
barycentrics there. A feature vertex that is split into coincident copies would make two
curves where there is one (and two corners, two pinned samples, at one point), so
``check_unsplit`` refuses that.
"""

import numpy as np

from .parameters import Parameter, ScatterError

# capscatter_feature_edges' angle_degrees (native/include/capscatter.h): in [0, 180].
FEATURE_ANGLE = Parameter(
    "feature_angle", float, 0.0, 180.0, default=30.0,
    description="Edges whose two faces' normals differ by more than this many degrees are "
                "feature curves")


class FeatureSpec:
    """Checked feature sources of one scatter: ``sharp`` (bool), ``angle`` (degrees, or None:
    not by angle), ``boundary`` (bool); at least one of them is on."""

    __slots__ = ("sharp", "angle", "boundary")

    def __init__(self, sharp=False, angle=None, boundary=False):
        self.sharp = sharp
        self.angle = angle
        self.boundary = boundary

    def key(self):
        """A plain value that changes with any setting (for the out-of-date check)."""
        return ("features", self.sharp, self.angle, self.boundary)

    def words(self):
        """What the sources are, for messages: 'marked sharp or sharper than 30 degrees'."""
        parts = []
        if self.sharp:
            parts.append("marked sharp")
        if self.angle is not None:
            parts.append("sharper than %g degrees" % self.angle)
        if self.boundary:
            parts.append("on the open boundary")
        return " or ".join(parts)


def _as_bool(value, label):
    if not isinstance(value, (bool, np.bool_)):
        raise ScatterError("%s must be True or False, not %r" % (label, value))
    return bool(value)


def feature_spec(sharp=False, angle=None, boundary=False):
    """The API's feature arguments as a FeatureSpec, or None when none is asked for (no
    feature curves). Raises ScatterError for a value outside its domain."""
    sharp = _as_bool(sharp, "feature_sharp")
    boundary = _as_bool(boundary, "feature_boundary")
    if angle is not None:
        angle = FEATURE_ANGLE.check(angle)
    if not sharp and angle is None and not boundary:
        return None
    return FeatureSpec(sharp, angle, boundary)


def edge_keys(pairs, n_vertices):
    """One int64 per undirected edge (a, b): min * n + max."""
    p = np.asarray(pairs, np.int64).reshape(-1, 2)
    return p.min(axis=1) * int(n_vertices) + p.max(axis=1)


def unique_edges(pairs, n_vertices):
    """The undirected edges of ``pairs`` as (a, b) with a < b, sorted, once each."""
    keys = np.unique(edge_keys(pairs, n_vertices))
    return np.stack([keys // n_vertices, keys % n_vertices], axis=1).astype(np.int32)


def triangle_edges(triangles):
    """The (a, b) pairs of the three sides of every triangle (3 m x 2, side k of triangle f at
    3 f + k: corners k and k + 1)."""
    t = np.asarray(triangles, np.int64).reshape(-1, 3)
    return np.stack([t, np.roll(t, -1, axis=1)], axis=2).reshape(-1, 2)


def face_edges(pairs, triangles, n_vertices):
    """The pairs that are sides of a triangle (a loose or wire edge holds no sample), unique,
    (a, b) with a < b."""
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    if len(pairs) == 0:
        return np.zeros((0, 2), np.int32)
    sides = np.unique(edge_keys(triangle_edges(triangles), n_vertices))
    keep = np.isin(edge_keys(pairs, n_vertices), sides)
    return unique_edges(pairs[keep], n_vertices)


# Corner k of a triangle has barycentrics w_k = (1 - u - v, u, v) in its parent; a point lies
# on the parent's side (j, j + 1) when its weight of the opposite corner j + 2 is zero. The
# derived corners are exact midpoints and copies, so the test is exact up to this slack.
_ON_SIDE = 1e-12


def derived_edges(pairs, parent_triangles, triangles, parent_face, corner_uv):
    """The feature edges of a derived mesh: the sides of its triangles that lie on a feature
    edge of the parent mesh.

    Inputs: pairs (k x 2, parent vertex indices), parent_triangles (the parent mesh's, m x 3),
    triangles (the derived mesh's, d x 3), parent_face (d: the parent triangle each derived
    triangle lies in), corner_uv (d x 3 x 2: its corners' (u, v) there), as
    capscatter_refined_parents gives them. Output: (a, b) pairs of derived vertices, a < b,
    unique."""
    parent_triangles = np.asarray(parent_triangles, np.int64).reshape(-1, 3)
    triangles = np.asarray(triangles, np.int64).reshape(-1, 3)
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    if len(pairs) == 0 or len(triangles) == 0:
        return np.zeros((0, 2), np.int32)
    n_parent = int(max(parent_triangles.max(), pairs.max())) + 1
    n_derived = int(triangles.max()) + 1
    wanted = np.unique(edge_keys(pairs, n_parent))
    uv = np.asarray(corner_uv, np.float64).reshape(-1, 3, 2)
    w = np.concatenate([1.0 - uv.sum(axis=2, keepdims=True), uv], axis=2)  # d x corner x parent
    parents = parent_triangles[np.asarray(parent_face, np.int64)]
    found = []
    for j in range(3):   # the parent's side (j, j + 1), opposite corner j + 2
        side = edge_keys(np.stack([parents[:, j], parents[:, (j + 1) % 3]], axis=1), n_parent)
        is_feature = np.isin(side, wanted)
        off = np.abs(w[:, :, (j + 2) % 3]) <= _ON_SIDE        # d x 3: corner on that side
        for k in range(3):   # the derived side (k, k + 1)
            hit = is_feature & off[:, k] & off[:, (k + 1) % 3]
            found.append(np.stack([triangles[hit, k], triangles[hit, (k + 1) % 3]], axis=1))
    out = np.concatenate(found)
    out = out[out[:, 0] != out[:, 1]]
    return unique_edges(out, n_derived) if len(out) else np.zeros((0, 2), np.int32)


def identity_parents(n_triangles):
    """(parent_face, corner_uv) of a derived mesh whose triangles keep their order and
    corners (capscatter_split_corners)."""
    uv = np.tile(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), (int(n_triangles), 1, 1))
    return np.arange(int(n_triangles)), uv


def coincident_vertex(vertices, pairs):
    """A vertex of the feature edges ``pairs`` that has the same position as another of them,
    or None."""
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    if len(pairs) == 0:
        return None
    used = np.unique(pairs)
    pos = np.asarray(vertices, np.float64)[used]
    _, first, counts = np.unique(pos, axis=0, return_index=True, return_counts=True)
    if np.all(counts == 1):
        return None
    return int(used[first[np.argmax(counts > 1)]])


def check_unsplit(vertices, pairs, surface_name, why):
    """ScatterError when two feature vertices coincide (see the module's comment); ``why`` says
    what splits them."""
    v = coincident_vertex(vertices, pairs)
    if v is not None:
        raise ScatterError(
            "feature curves on '%s' meet a vertex that is split into coincident copies (at %s): "
            "%s; feature curves need one vertex at each point along them"
            % (surface_name, ", ".join("%.6g" % x for x in np.asarray(vertices)[v]), why))


# ------------------------------------------------------------------------------------------
# The panel's settings (Object.capacity_scatter: use_features, feature_sharp, feature_by_angle,
# feature_angle in degrees, feature_boundary)
# ------------------------------------------------------------------------------------------

def spec_from_settings(st):
    """The FeatureSpec of the panel's Sharp Features settings (None: Keep on Features off).
    Raises ScatterError when it is on without a source, or for a value outside its domain."""
    if not st.use_features:
        return None
    spec = feature_spec(bool(st.feature_sharp),
                        float(st.feature_angle) if st.feature_by_angle else None,
                        bool(st.feature_boundary))
    if spec is None:
        raise ScatterError("Keep on Features is on but no source is chosen: Marked Sharp, "
                           "By Angle or Boundary")
    return spec


def settings_signature(st):
    """The Sharp Features settings that decide the samples, as a plain value (None: off)."""
    if not st.use_features:
        return None
    return ("features", bool(st.feature_sharp),
            float(st.feature_angle) if st.feature_by_angle else None,
            bool(st.feature_boundary))
