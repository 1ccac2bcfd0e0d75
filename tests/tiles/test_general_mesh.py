"""Tiled scatters of a general mesh: a closed torus, turned so that no world plane suits it,
tiled in its principal frame on LocalClusters of 1 and 2 workers. The merged result must be the
global solution (every cell of the diagram of all samples on the user's surface within the
tolerance, exact counts per group), with its samples on the user's triangles, the same bytes for
both worker counts, and certified by the check windows."""

import numpy as np
import pytest
from dask.distributed import Client, LocalCluster

from capscatter_tiles import TilesError, certificate, files, run_tiles
from capscatter_tiles.binding import native

from conftest import standing_torus

COUNTS, CAPS = [400, 60], [1.0, 2.0]
OPTIONS = dict(tiles=(2, 2), seed=5, tolerance=1e-4)


def _turned_torus():
    V, F = standing_torus()
    q, _ = np.linalg.qr(np.random.default_rng(11).normal(size=(3, 3)))
    return V @ (q * np.sign(np.linalg.det(q))).T + [3.0, -1.0, 2.0], F


def _cluster(workers):
    return LocalCluster(n_workers=workers, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0")


@pytest.fixture(scope="module")
def torus_run():
    V, F = _turned_torus()
    with _cluster(1) as cluster, Client(cluster) as client:
        result = run_tiles(V, F, COUNTS, CAPS, client=client, **OPTIONS)
    return V, F, result


def test_tiled_closed_mesh_is_the_global_solution(torus_run):
    V, F, result = torus_run
    assert result.stats["frame"] == "principal"
    assert list(np.bincount(result.groups)) == COUNTS
    mesh = native().Mesh(V, F)
    masses = mesh.rpd(result.positions, result.weights)[0]
    assert np.max(np.abs(masses - result.capacities) / result.capacities) <= OPTIONS["tolerance"]
    assert np.allclose(masses, result.masses, rtol=1e-9)
    assert result.capacities.sum() == pytest.approx(mesh.measure()[1], rel=1e-12)
    assert result.stats["certificate_margin"] > 1
    assert result.stats["tile_mass_error"] < 1e-12
    assert result.stats["sweep_errors"][0] > 10 * OPTIONS["tolerance"]
    # On the user's triangles: each position is its face's point at its barycentric coordinates.
    a, b, c = (V[F[result.faces, k]] for k in range(3))
    u, v = result.barycentric[:, :1], result.barycentric[:, 1:]
    assert np.array_equal(result.positions, (1 - u - v) * a + u * b + v * c)
    normal = np.cross(b - a, c - a)
    assert (np.einsum("ij,ij->i", result.normals, normal) > 0).all()


def test_two_workers_give_the_same_bytes_on_a_closed_mesh(torus_run):
    V, F, result = torus_run
    with _cluster(2) as cluster, Client(cluster) as client:
        again = run_tiles(V, F, COUNTS, CAPS, client=client, **OPTIONS)
    assert files.sample_ply_bytes(again) == files.sample_ply_bytes(result)


def test_the_xy_plane_cannot_tile_a_standing_torus():
    V, F = standing_torus()
    with pytest.raises(TilesError, match="too small for the halo"):
        run_tiles(V, F, COUNTS, CAPS, frame="xy", client=object(), **OPTIONS)


def test_a_check_that_cannot_certify_is_an_error(monkeypatch):
    V, F = _turned_torus()
    monkeypatch.setattr(certificate, "MARGIN", 1e6)  # no distance is ever enough
    with _cluster(1) as cluster, Client(cluster) as client:
        with pytest.raises(TilesError, match="cannot be certified"):
            run_tiles(V, F, COUNTS, CAPS, client=client, **OPTIONS)
