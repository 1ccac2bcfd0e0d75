"""Progress and cancel through the C ABI's callback (what the modal Scatter relies on): the
sampler reports between the steps of every RPD evaluation and after every move of the samples,
not once per evaluation, and a cancel asked at any report stops the run there.

Wall-clock figures at 100K samples: bench/progress_bench.py (not a timed test)."""

import os

import numpy as np
import pytest

from test_native_domains import LIB

os.environ.setdefault("CAPSCATTER_LIBRARY", LIB)

from capacity_scatter import native  # noqa: E402


def _terrain(g=24):
    xs = np.linspace(-1.0, 1.0, g + 1)
    X, Y = np.meshgrid(xs, xs)
    V = np.c_[X.ravel(), Y.ravel(), 0.2 * np.sin(3 * X.ravel()) * np.cos(2 * Y.ravel())]
    T = []
    for j in range(g):
        for i in range(g):
            a = j * (g + 1) + i
            T += [(a, a + 1, a + g + 2), (a, a + g + 2, a + g + 1)]
    return V, np.array(T, np.int32)


@pytest.fixture(scope="module")
def mesh():
    assert native.load() is not None, native.load_error()
    m = native.Mesh(*_terrain())
    yield m
    m.close()


def _run(mesh, cancel_at=None, **kw):
    calls = []

    def progress(phase, fraction):
        calls.append((phase, fraction))
        return cancel_at is not None and len(calls) == cancel_at

    try:
        result = native.sample(mesh, [150, 50], [1.0, 4.0], seed=3, progress=progress, **kw)
    except native.NativeError as ex:
        return None, ex.status, calls
    return result, 0, calls


@pytest.mark.parametrize("options", [dict(), dict(randomness=False, max_rounds=3)])
def test_reports_between_the_steps_of_each_evaluation(mesh, options):
    result, status, calls = _run(mesh, **options)
    assert status == 0
    evaluations = result.stats["rpd_evaluations"]
    rounds = result.stats["rounds"]
    # Each evaluation: before it, after its triangulation, after its clipping; each round after
    # its move; the final "done".
    assert len(calls) >= 3 * evaluations + rounds + 1, (len(calls), evaluations, rounds)
    assert calls[-1] == ("done", 1.0)
    fractions = [f for _, f in calls]
    assert fractions == sorted(fractions) and 0.0 <= fractions[0] and fractions[-1] == 1.0


def test_cancel_at_any_report_stops_the_run_there(mesh):
    _, status, calls = _run(mesh)
    total = len(calls)
    assert status == 0 and total > 20
    for k in sorted(set(np.linspace(1, total, 12).astype(int))):
        result, status, seen = _run(mesh, cancel_at=k)
        assert result is None and status == native.STATUS_CANCELLED, k
        assert len(seen) == k, "a report after the cancel"
