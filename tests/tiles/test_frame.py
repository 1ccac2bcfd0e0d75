"""The frame of the tiles and the certificate of the check windows, without Dask."""

import numpy as np
import pytest

from capscatter_tiles import certificate, tasks
from capscatter_tiles import frame as tf
from capscatter_tiles import plan as tp
from capscatter_tiles.binding import native

from conftest import standing_torus, terrain


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_auto_frame_is_xy_for_a_height_field_and_principal_otherwise():
    V, F = terrain(8)
    assert tf.choose_frame("auto", V, F).name == "xy"
    T, G = standing_torus()
    assert tf.choose_frame("auto", T, G).name == "principal"
    assert tf.choose_frame("xy", T, G).identity
    with pytest.raises(ValueError, match="frame must be one of"):
        tf.choose_frame("diagonal", T, G)


def test_principal_frame_finds_the_plane_of_a_turned_torus():
    T, G = standing_torus()
    R = _rotation(4)
    turned = T @ R.T + [5.0, -2.0, 7.0]
    fr = tf.principal_frame(turned, G)
    assert np.allclose(fr.axes @ fr.axes.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(fr.axes) == pytest.approx(1.0)
    # The torus's axis (y before turning) is the frame's w; its centre the origin.
    assert abs(fr.axes[2] @ R[:, 1]) == pytest.approx(1.0, abs=1e-9)
    assert np.allclose(fr.origin, [5.0, -2.0, 7.0], atol=1e-9)
    # A rigid motion: the surface in the frame has the user's mass.
    moved = fr.to_frame(turned)
    assert native().Mesh(moved, G).measure()[1] == pytest.approx(native().Mesh(turned, G).measure()[1], rel=1e-12)
    # The mass's frame: a density rising along the torus's x moves the centre that way.
    heavy = tf.principal_frame(T, G, density=list(1.0 + 0.5 * (T[:, 0] > 0)))
    assert heavy.origin[0] > 0.1 and abs(heavy.origin[1]) < 1e-9
    d = turned[1:4] - turned[0]
    assert np.allclose(fr.vector_to_world(moved[1:4] - moved[0]), d, atol=1e-12)


def _check_parts(mesh_data, plan, halo, xy, positions, weights):
    """Every check window's sites, own flags, masses and tasks.cell_reach result."""
    parts, results, masses = [], [], []
    for win in tp.check_windows(plan, halo):
        ids = np.nonzero(tp.in_box(xy, win.surface))[0]
        own = tp.in_box(xy[ids], win.free)
        parts.append((ids, own))
        results.append(tasks.cell_reach(mesh_data, win.surface, win.free, positions[ids], weights[ids],
                                        own.astype(np.uint8), 1))
        part = tasks.native_mesh(mesh_data).clip_box(win.surface)
        masses.append(part.rpd(positions[ids], weights[ids])[0][own])
    return parts, results, masses


@pytest.mark.parametrize("noise", [0.0, 0.3])
def test_certified_cells_are_the_cells_of_the_whole_surface(noise):
    """On a closed surface in its frame, with the weights of a solution and with noisy ones: every
    cell the certificate accepts has, in its check window, its mass on the whole surface; a wide
    halo certifies every cell of the solution, and a narrow one leaves cells out, some of them
    truly cut short."""
    T, G = standing_torus()
    fr = tf.principal_frame(T, G)
    data = tasks.SurfaceData(fr.to_frame(T), G)
    mesh = tasks.native_mesh(data)
    r = native().sample(mesh, [300, 20], [1.0, 3.0], seed=2, tolerance=1e-6)
    spacing = np.sqrt(2.0 * 3 * r.capacities.min() / np.sqrt(3.0))
    w = r.weights + noise * spacing ** 2 * np.random.default_rng(5).standard_normal(len(r.weights))
    whole = mesh.rpd(r.positions, w)[0]
    xy = r.positions[:, :2]
    v = data.vertices
    bbox = (v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max())
    plan = tp.TilePlan([-tp.INF, 0.3, tp.INF], [[-tp.INF, -0.2, tp.INF]] * 2, np.ones((2, 2, 1), np.int64), 1.0,
                       bbox)
    cut_short = 0
    for halo, all_certified in ((2.5 * spacing, True if noise == 0 else None), (0.4 * spacing, False)):
        parts, results, masses = _check_parts(data, plan, halo, xy, r.positions, w)
        windows = [(win.free, win.surface) for win in tp.check_windows(plan, halo)]
        flags, least = certificate.certify_windows(windows, parts, results, xy, w)
        for (ids, own), m in zip(parts, masses):
            mine = ids[own]
            ok = flags[mine]
            assert np.allclose(m[ok], whole[mine][ok], rtol=1e-9, atol=1e-12 * whole.max())
            cut_short += int((~np.isclose(m[~ok], whole[mine][~ok], rtol=1e-9)).sum())
        if all_certified is True:
            assert flags.all() and least > 1
        elif all_certified is False:
            assert not flags.all() and least <= 1
    assert cut_short > 0


def test_reach_is_the_farthest_point_of_a_cell_and_of_its_part_over_a_box():
    # The unit square, two sites with a bisector at x = 0.5: each cell a half of the square.
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    mesh = native().Mesh(V, np.array([[0, 1, 2], [0, 2, 3]], np.int32))
    sites = np.array([[0.25, 0.5, 0.0], [0.75, 0.5, 0.0]])
    reach, box_reach = mesh.rpd_reach(sites, box=(-tp.INF, 0.4, 0.0, 0.3))
    assert np.allclose(reach, np.hypot(0.25, 0.5), rtol=1e-12)
    assert box_reach[0] == pytest.approx(np.hypot(0.25, 0.5), rel=1e-12)  # corner (0, 0)
    assert box_reach[1] == 0  # no part of cell 1 lies over the box
    # A weight moves the bisector: cell 0 then reaches x = 0.75 (w_0 - w_1 = 2 d t, t = 0.25).
    reach = mesh.rpd_reach(sites, weights=[0.25, 0.0])
    assert reach[0] == pytest.approx(np.hypot(0.5, 0.5), rel=1e-12)
    assert reach[1] == pytest.approx(np.hypot(0.25, 0.5), rel=1e-12)
