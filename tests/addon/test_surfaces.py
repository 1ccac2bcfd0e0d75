"""Several surfaces merged for the sampler and split back per surface, without Blender
(surfaces.py)."""

import sys
import types

import numpy as np
import pytest

from capacity_scatter.surfaces import SurfaceSet, merge_warm_starts, split_by_part


def test_no_bpy_imported():
    assert "bpy" not in sys.modules


def part(matrix, density=None):
    """A unit square (two triangles) of an object with world ``matrix``, in its frame."""
    local = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float64)
    m = np.asarray(matrix, np.float64)
    frame = local @ m[:3, :3].T
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    a, b, c = frame[tris[:, 0]], frame[tris[:, 1]], frame[tris[:, 2]]
    area = float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())
    return types.SimpleNamespace(vertices=frame, triangles=tris, density=density, area=area,
                                 matrix=m)


def matrix(scale=(1.0, 1.0, 1.0), angle=0.0, t=(0.0, 0.0, 0.0)):
    c, s = np.cos(angle), np.sin(angle)
    m = np.eye(4)
    m[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.diag(scale)
    m[:3, 3] = t
    return m


@pytest.fixture
def merged():
    return SurfaceSet([part(matrix(t=(100.0, 0.0, 0.0))),
                       part(matrix((1.0, 3.0, 1.0), 0.5, (104.0, 2.0, 1.0)), np.full(4, 0.5))])


def test_merged_mesh_is_in_the_owners_frame(merged):
    assert merged.area == pytest.approx(4.0)
    assert merged.triangles.tolist() == [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]]
    # Vertex 4 is the second part's origin: (104, 2, 1) in the world, (4, 2, 1) in the frame.
    assert np.allclose(merged.vertices[4], [4.0, 2.0, 1.0])
    assert np.allclose(merged.vertices[:4, 2], 0.0)
    # A uniform part gets density 1 beside a painted one.
    assert merged.density.tolist() == [1.0] * 4 + [0.5] * 4


def test_uniform_parts_keep_no_density():
    assert SurfaceSet([part(np.eye(4)), part(np.eye(4))]).density is None


def test_samples_go_back_to_their_parts_local_space(merged):
    faces = np.array([3, 0, 2, 1])
    sel = split_by_part(merged, faces)
    assert [s.tolist() for s in sel] == [[1, 3], [0, 2]]
    local = np.array([[0.25, 0.5, 0.0], [0.75, 0.1, 0.0]])
    for k in range(2):
        frame = merged.frame_points(local, k)
        assert np.allclose(merged.local_points(frame, k), local, atol=1e-12)
    # The second part's local point (1, 1, 0) is the world point M (1, 1, 0) + t.
    m = merged.parts[1].matrix
    world = merged.frame_points(np.array([[1.0, 1.0, 0.0]]), 1) + merged.matrix[:3, 3]
    assert np.allclose(world, m[:3, :3] @ [1.0, 1.0, 0.0] + m[:3, 3])
    up = merged.local_normals(np.array([[0.0, 0.0, 1.0]]), 1)
    assert np.allclose(up, [[0.0, 0.0, 1.0]])


def test_warm_starts_of_the_parts_are_merged_in_the_owners_frame(merged):
    stored = [dict(local=np.array([[0.5, 0.5, 0.0]]), group=np.array([1]),
                   weight=np.array([0.1]), id=np.array([7])),
              dict(local=np.array([[0.0, 0.0, 0.0]]), group=np.array([0]),
                   weight=None, id=np.array([3]))]
    w = merge_warm_starts(merged, stored)
    assert np.allclose(w["positions"], [[0.5, 0.5, 0.0], [4.0, 2.0, 1.0]])
    assert w["group"].tolist() == [1, 0] and w["id"].tolist() == [7, 3]
    assert "weight" not in w      # not on every part: dropped
    assert merge_warm_starts(merged, [None, None]) is None
    only = merge_warm_starts(merged, [None, stored[1]])
    assert np.allclose(only["positions"], [[4.0, 2.0, 1.0]])


def test_feature_edges_are_offset_to_the_merged_vertices():
    a, b = part(np.eye(4)), part(matrix(t=(5.0, 0.0, 0.0)))
    assert SurfaceSet([a, b]).feature_edges is None
    a.feature_edges = np.array([[0, 1], [1, 2]], np.int32)
    merged = SurfaceSet([a, b])
    assert merged.feature_edges.tolist() == [[0, 1], [1, 2]]
    b.feature_edges = np.array([[2, 3]], np.int32)
    merged = SurfaceSet([a, b])
    assert merged.feature_edges.tolist() == [[0, 1], [1, 2], [6, 7]]
    assert merged.feature_edges.dtype == np.int32
