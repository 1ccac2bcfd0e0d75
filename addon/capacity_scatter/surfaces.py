# SPDX-License-Identifier: GPL-2.0-or-later
"""Several surfaces scattered as one (no bpy).

A scatter's surfaces are its own object (the owner, which holds the settings) and any others
it names. The sampler sees one mesh: the surfaces' triangles side by side, every vertex in the
owner's frame (world axes and scale, origin at the owner's origin), so restricted power cells
and capacities are exact across all of them. Each sample then goes to the surface whose
triangle holds it and is stored in that surface's local space (its own result object, a child
of that surface), so it follows its own surface.
"""

import numpy as np

from . import transform


class SurfaceSet:
    """The surfaces of one scatter, merged for the sampler.

    Inputs: parts, a list of surfaces as density.SurfaceData gives them (vertices in the
    object's frame, triangles, per-vertex density or None, area, 4x4 world matrix); the first
    is the owner's. Attributes: vertices, triangles, density (None when every part is
    uniform), area, matrix (the owner's, as for one surface), part_translation (k: origin of
    part k's frame in the owner's frame), tri_start (k: index of part k's first triangle; one
    more entry, the total), feature_edges (the parts' feature curves as pairs of the merged
    vertices, k x 2; None when no part has any: features.py)."""

    def __init__(self, parts):
        if not parts:
            raise ValueError("a scatter needs at least one surface")
        self.parts = list(parts)
        self.matrix = self.parts[0].matrix
        origin = self.matrix[:3, 3]
        self.part_translation = [p.matrix[:3, 3] - origin for p in self.parts]
        vstart = np.cumsum([0] + [len(p.vertices) for p in self.parts])
        self.tri_start = np.cumsum([0] + [len(p.triangles) for p in self.parts])
        self.vertices = np.concatenate([p.vertices + t for p, t in
                                        zip(self.parts, self.part_translation)])
        self.triangles = np.concatenate([p.triangles + vs for p, vs in
                                         zip(self.parts, vstart)]).astype(np.int32)
        if all(p.density is None for p in self.parts):
            self.density = None
        else:
            self.density = np.concatenate([
                np.ones(len(p.vertices)) if p.density is None else p.density
                for p in self.parts])
        self.area = float(sum(p.area for p in self.parts))
        edges = [getattr(p, "feature_edges", None) for p in self.parts]
        if all(e is None for e in edges):
            self.feature_edges = None
        else:
            self.feature_edges = np.concatenate([
                np.zeros((0, 2), np.int32) if e is None else np.asarray(e).reshape(-1, 2) + vs
                for e, vs in zip(edges, vstart)]).astype(np.int32)
        self.n_vertices = len(self.vertices)
        self.n_triangles = len(self.triangles)

    def part_of_faces(self, faces):
        """Index of the part holding each of the merged triangles ``faces``."""
        return np.searchsorted(self.tri_start, np.asarray(faces), side="right") - 1

    def frame_points(self, local, k=0):
        """Owner-frame coordinates of part k's local-space points (n x 3)."""
        return transform.frame_positions(local, self.parts[k].matrix) + self.part_translation[k]

    def local_points(self, frame, k=0):
        """Part k's local coordinates of owner-frame points (n x 3)."""
        return transform.local_positions(np.asarray(frame, np.float64)
                                         - self.part_translation[k], self.parts[k].matrix)

    def local_normals(self, frame_normals, k=0):
        """Part k's unit local normals of owner-frame (world-axis) normals."""
        return transform.local_normals(frame_normals, self.parts[k].matrix)


def split_by_part(surface_set, faces):
    """For each part, the indices (ascending) of the samples on its triangles."""
    part = surface_set.part_of_faces(faces)
    return [np.nonzero(part == k)[0] for k in range(len(surface_set.parts))]


def merge_warm_starts(surface_set, stored):
    """One warm start (dict(positions, group, weight, id) in the owner's frame) from the
    points stored on the parts' results: ``stored[k]`` is dict(local, group, weight, id) of
    part k's result or None (no result yet). Attributes missing on any result are dropped
    (None when no part has a result)."""
    chunks = [(k, s) for k, s in enumerate(stored) if s is not None]
    if not chunks:
        return None
    out = {"positions": np.concatenate([surface_set.frame_points(s["local"], k)
                                        for k, s in chunks])}
    for key, dtype in (("group", np.int32), ("weight", np.float64), ("id", np.int64)):
        if all(s.get(key) is not None for _, s in chunks):
            out[key] = np.concatenate([np.asarray(s[key], dtype) for _, s in chunks])
    return out
