"""The tiled runner on real Dask clusters: a LocalCluster of 1 and of 2 worker processes, and a
scheduler with two worker processes on 127.0.0.1 started here, one of them killed mid-run.
Every run must give the same bytes, and the merged result must be a global solution: every
cell of the restricted power diagram of all samples on the whole surface within the tolerance,
exact counts per group."""

import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest
from dask.distributed import Client, LocalCluster

from capscatter_tiles import TilesCancelled, TilesError, files, run_tiles
from capscatter_tiles.binding import native

from conftest import ADDON, ROOT, write_off

COUNTS, CAPS = [400, 60], [1.0, 4.0]
OPTIONS = dict(tiles=(2, 2), seed=3, tolerance=1e-4)


def _run(surface, **kw):
    V, F = surface
    return run_tiles(V, F, COUNTS, CAPS, **dict(OPTIONS, **kw))


def _run_on_one_worker(surface, **kw):
    """_run on a LocalCluster of one worker process."""
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0") as cluster, \
            Client(cluster) as client:
        return _run(surface, client=client, **kw)


@pytest.fixture(scope="module")
def reference(surface):
    """One worker process: the bytes every other run must reproduce."""
    result = _run_on_one_worker(surface)
    return result, files.sample_ply_bytes(result)


def test_merged_result_is_a_global_solution(surface, reference):
    result, _ = reference
    V, F = surface
    assert list(np.bincount(result.groups)) == COUNTS
    masses = native().Mesh(V, F).rpd(result.positions, result.weights)[0]
    err = np.abs(masses - result.capacities) / result.capacities
    assert err.max() <= OPTIONS["tolerance"]
    assert np.allclose(masses, result.masses, rtol=1e-9)  # the per-tile check saw the same cells
    total = native().Mesh(V, F).measure()[1]
    assert result.capacities.sum() == pytest.approx(total, rel=1e-12)
    assert np.allclose(result.capacities[result.groups == 1], 4 * result.capacities[result.groups == 0][0])
    assert result.stats["sweep_errors"][0] > 10 * OPTIONS["tolerance"]  # the seams needed the sweeps


def test_ply_has_the_columns_of_capscatter_sample(surface, reference, tmp_path):
    _, data = reference
    V, F = surface
    mesh = tmp_path / "t.off"
    write_off(mesh, V, F)
    out = tmp_path / "s.ply"
    subprocess.run([os.path.join(ROOT, "build", "bin", "capscatter"), "sample", str(mesh), "-n", "20",
                    "-o", str(out)], check=True, capture_output=True)
    theirs = out.read_bytes()
    head = lambda b: b[:b.index(b"end_header\n")].split(b"\n")
    assert [l for l in head(data) if not l.startswith(b"element")] == \
           [l for l in head(theirs) if not l.startswith(b"element")]
    assert b"element vertex %d" % sum(COUNTS) in head(data)


def test_two_workers_give_the_same_bytes(surface, reference):
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0") as cluster, \
            Client(cluster) as client:
        assert files.sample_ply_bytes(_run(surface, client=client)) == reference[1]


@pytest.fixture
def loopback_cluster(tmp_path):
    """A scheduler and two worker processes (each under its nanny) on 127.0.0.1."""
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    env = dict(os.environ, PYTHONPATH=ADDON)
    info = str(tmp_path / "scheduler.json")
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", info], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([dask, "worker", "--scheduler-file", info, "--host", "127.0.0.1",
                                           "--nthreads", "1", "--no-dashboard"], env=env,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.time() + 60
        while not os.path.exists(info) and time.time() < deadline:
            time.sleep(0.2)
        client = Client(scheduler_file=info, timeout=60)
        client.wait_for_workers(2, timeout=60)
        yield client
        client.close()
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_killed_worker_changes_nothing(surface, reference, loopback_cluster):
    client = loopback_cluster
    assert all(addr.startswith("tcp://127.0.0.1:") for addr in client.scheduler_info()["workers"])
    killed = []

    def progress(phase, window, done, total):
        # Kill a worker process that is running a task, once, in the first sweep.
        if not killed and phase.startswith("corners"):
            busy = [addr for addr, keys in client.processing().items() if keys]
            if busy:
                pid = client.run(os.getpid, workers=busy[:1])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
        return False

    result = _run(surface, client=client, progress=progress)
    assert killed, "no worker was busy to be killed"
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    assert files.sample_ply_bytes(result) == reference[1]


def test_cancel_and_bad_input(surface):
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0") as cluster, \
            Client(cluster) as client:
        seen = []
        with pytest.raises(TilesCancelled):
            _run(surface, client=client, progress=lambda *a: seen.append(a) or True)
        assert len(seen) == 1 and seen[0][0] == "tiles"
        with pytest.raises(TilesError, match="at least 1 x 1"):
            _run(surface, client=client, tiles=(0, 2))
        with pytest.raises(TilesError, match="too small for the halo"):
            _run(surface, client=client, tiles=(40, 1))
        V, F = surface
        with pytest.raises(TilesError, match="tile .* gets no sample"):
            run_tiles(V, F, [2], tiles=(4, 1), client=client)


def test_a_check_that_cannot_be_certified_is_done_again_in_grown_windows(surface, monkeypatch):
    # Check windows reaching 0.6 halos are too small for the certificate of some cells: the
    # check is evaluated again in windows grown beyond the factor that was lacking, and the
    # result is a certified global solution (the sweeps are the same, so are the samples).
    from capscatter_tiles import runner
    monkeypatch.setattr(runner, "CHECK_REACH", 0.6)
    result = _run_on_one_worker(surface)
    assert result.stats["check_reach"] > 0.6 and result.stats["certificate_margin"] > 1
    V, F = surface
    masses = native().Mesh(V, F).rpd(result.positions, result.weights)[0]
    assert (np.abs(masses - result.capacities) / result.capacities).max() <= OPTIONS["tolerance"]
    assert np.allclose(masses, result.masses, rtol=1e-9)
    monkeypatch.setattr(runner, "CHECK_RETRIES", 0)
    with pytest.raises(TilesError, match="cannot be certified"):
        _run_on_one_worker(surface)


def test_windows_solve_to_a_fraction_of_the_tolerance(surface, monkeypatch):
    # The sweeps' windows solve to WINDOW_TOLERANCE times the run's tolerance (the sweeps level
    # off about where the windows leave their cells), and the result is a global solution.
    from capscatter_tiles import runner, tasks
    seen = []
    run = runner._Phase.run

    def recording(self, name, calls):
        seen.extend(call[7] for _, call in calls if call[0] is tasks.solve_window)
        return run(self, name, calls)

    monkeypatch.setattr(runner._Phase, "run", recording)
    result = _run_on_one_worker(surface)
    assert seen and set(seen) == {runner.WINDOW_TOLERANCE * OPTIONS["tolerance"]}
    assert runner.WINDOW_TOLERANCE < 1
    V, F = surface
    masses = native().Mesh(V, F).rpd(result.positions, result.weights)[0]
    assert (np.abs(masses - result.capacities) / result.capacities).max() <= OPTIONS["tolerance"]


def test_each_checks_error_is_logged_as_it_is_known(surface, caplog):
    # A run stopped part way must still tell how far its sweeps got: each check's largest
    # error is logged when that check ends, the same figures as the result's sweep_errors.
    caplog.set_level("INFO", logger="capscatter_tiles")
    result = _run_on_one_worker(surface)
    errors = result.stats["sweep_errors"]
    lines = [r.getMessage() for r in caplog.records if r.name == "capscatter_tiles"]
    tol = OPTIONS["tolerance"]
    assert lines == (["before the sweeps: max relative capacity error %.3g (tolerance %g)" % (errors[0], tol)]
                     + ["after sweep %d: max relative capacity error %.3g (tolerance %g)" % (k, e, tol)
                        for k, e in enumerate(errors[1:])])
    assert len(errors) >= 2
