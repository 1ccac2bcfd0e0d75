"""The coarse step of the sweeps (coarse.py), without Dask."""

import numpy as np

from capscatter_tiles import coarse
from capscatter_tiles import plan as tp
from capscatter_tiles.binding import native


def test_hats_are_a_partition_of_unity_reproducing_linear_fields():
    lat = coarse.Lattice((0.0, 10.0, -2.0, 4.0), 4, 3)
    xy = np.random.default_rng(2).random((500, 2)) * [10, 6] + [0, -2]
    xy[:3] = [[0, -2], [10, 4], [10, -2]]  # corners of the box
    ids, values = lat.hats(xy)
    assert np.allclose(values.sum(axis=1), 1.0) and (values >= 0).all()
    assert ids.min() >= 0 and ids.max() < lat.size
    nodes = np.array([[x, y] for y in np.linspace(-2, 4, 4) for x in np.linspace(0, 10, 5)])
    field = 3 * nodes[:, 0] - 2 * nodes[:, 1] + 1
    assert np.allclose((values * field[ids]).sum(axis=1), 3 * xy[:, 0] - 2 * xy[:, 1] + 1)


def _solved(surface, n):
    V, F = surface
    mesh = native().Mesh(V, F)
    r = native().sample(mesh, [n], seed=1, tolerance=1e-8)
    return mesh, r


def test_check_windows_add_up_to_the_whole_galerkin_matrix(surface):
    mesh, r = _solved(surface, 300)
    lat = coarse.Lattice((0.0, 10.0, 0.0, 10.0), 4, 4)
    pairs, c = mesh.rpd_hessian(r.positions, r.weights)
    whole = coarse.galerkin_part(lat, r.positions[:, :2], pairs, c, np.ones(len(pairs), bool))
    plan = tp.TilePlan([-tp.INF, 4.6, tp.INF], [[-tp.INF, 5.2, tp.INF]] * 2, np.ones((2, 2, 1), np.int64),
                       1.0, (0.0, 10.0, 0.0, 10.0))
    summed = np.zeros_like(whole)
    for w in tp.check_windows(plan, 2.5):
        ids = np.nonzero(tp.in_box(r.positions[:, :2], w.surface))[0]
        own = tp.in_box(r.positions[ids, :2], w.free)
        p, cw = mesh.clip_box(w.surface).rpd_hessian(r.positions[ids], r.weights[ids])
        summed += coarse.galerkin_part(lat, r.positions[ids, :2], p, cw, own[p[:, 0]])
    assert np.allclose(summed, whole, rtol=1e-9, atol=1e-12 * np.abs(whole).max())


def test_coarse_step_removes_a_smooth_weight_error(surface):
    mesh, r = _solved(surface, 300)
    xy = r.positions[:, :2]
    bumped = r.weights + 0.02 * np.sin(0.4 * xy[:, 0]) * np.cos(0.3 * xy[:, 1])
    lat = coarse.Lattice((0.0, 10.0, 0.0, 10.0), 4, 4)
    masses = mesh.rpd(r.positions, bumped)[0]
    pairs, c = mesh.rpd_hessian(r.positions, bumped)
    galerkin = coarse.galerkin_part(lat, xy, pairs, c, np.ones(len(pairs), bool))
    fixed = bumped + coarse.step(lat, galerkin, xy, r.capacities - masses)
    after = mesh.rpd(r.positions, fixed)[0]
    # Its coarse part (what the windows pass around) is gone to first order, and the cells are
    # closer to their targets.
    coarse_before = np.abs(coarse.restrict(lat, xy, r.capacities - masses)).sum()
    coarse_after = np.abs(coarse.restrict(lat, xy, r.capacities - after)).sum()
    assert coarse_after < 0.05 * coarse_before
    assert np.abs(after - r.capacities).sum() < 0.7 * np.abs(masses - r.capacities).sum()


def test_two_layers_move_mass_between_the_sides_of_a_closed_surface():
    """A closed torus in its principal frame with its front cells (w >= 0) heavier than its back
    ones: the hats of (u, v) alone see no coarse residual, the two-layer lattice removes most
    of it."""
    from capscatter_tiles import frame as tf
    from conftest import standing_torus

    T, G = standing_torus()
    fr = tf.principal_frame(T, G)
    mesh = native().Mesh(fr.to_frame(T), G)
    r = native().sample(mesh, [300], seed=1, tolerance=1e-8)
    spacing2 = 2 * r.capacities[0] / np.sqrt(3)
    bumped = r.weights + 0.05 * spacing2 * np.sign(r.positions[:, 2])
    masses = mesh.rpd(r.positions, bumped)[0]
    pairs, c = mesh.rpd_hessian(r.positions, bumped)
    box = (-5.0, 5.0, -5.0, 5.0)
    before = np.abs(masses - r.capacities).sum()
    after = {}
    for layers in (1, 2):
        lat = coarse.Lattice(box, 4, 4, layers)
        galerkin = coarse.galerkin_part(lat, r.positions, pairs, c, np.ones(len(pairs), bool))
        fixed = bumped + coarse.step(lat, galerkin, r.positions, r.capacities - masses)
        after[layers] = np.abs(mesh.rpd(r.positions, fixed)[0] - r.capacities).sum()
    assert after[2] < 0.05 * before
    assert after[1] > 0.9 * before
