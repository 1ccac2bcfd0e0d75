"""A cancel stops the running tasks, not only the client: on a real LocalCluster, a run whose
first tasks sample large tiles (many seconds each) is cancelled once they run; the run must end
far sooner than its tasks would, and the worker must be free again at once (a task still running
would hold its only thread). The command line, interrupted the same way, must write nothing."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from dask.distributed import Client, LocalCluster

from capscatter_tiles import TilesCancelled, run_tiles

from conftest import ADDON, terrain, write_off

BIG = [120000]  # two tiles of 60000 samples: each many seconds on its own
PROMPT = 10.0   # seconds a cancelled run may take to end (a tile task takes far longer)


def test_cancel_event_stops_the_running_task():
    V, F = terrain()
    cancel = threading.Event()
    started = threading.Event()

    def progress(phase, window, done, total):
        if phase == "tiles" and window is None:
            started.set()
        return False

    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0") as cluster, \
            Client(cluster) as client:
        outcome = []

        def run():
            try:
                run_tiles(V, F, BIG, tiles=(2, 1), client=client, progress=progress, cancel=cancel)
            except BaseException as ex:  # noqa: B902 - handed to the test thread
                outcome.append(ex)

        runner = threading.Thread(target=run)
        runner.start()
        assert started.wait(120)
        deadline = time.time() + 60
        while not any(client.processing().values()) and time.time() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)  # the first tile's sampling is under way
        cancelled_at = time.time()
        cancel.set()
        runner.join(PROMPT)
        assert not runner.is_alive(), "the run did not end within %g s of the cancel" % PROMPT
        assert len(outcome) == 1 and isinstance(outcome[0], TilesCancelled)
        # The worker's only thread is free: the sampling task stopped.
        assert client.submit(sum, [1, 2], pure=False).result(timeout=PROMPT) == 3
        assert time.time() - cancelled_at < PROMPT


def test_interrupted_command_line_writes_nothing(tmp_path):
    V, F = terrain()
    mesh = tmp_path / "t.off"
    write_off(mesh, V, F)
    out = tmp_path / "out.ply"
    env = dict(os.environ, PYTHONPATH=ADDON)
    proc = subprocess.Popen([sys.executable, "-m", "capscatter_tiles", str(mesh), "-n", str(BIG[0]), "--tiles", "2x1",
                             "--workers", "1", "-o", str(out)], env=env, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        deadline = time.time() + 120
        while time.time() < deadline:
            line = proc.stderr.readline()
            lines.append(line)
            if line.startswith("tiles: 2 tasks started") or not line:
                break
        assert lines[-1].startswith("tiles: 2 tasks started"), "".join(lines)
        time.sleep(2.0)  # the first tile's sampling is under way
        proc.send_signal(signal.SIGINT)
        rest = proc.communicate(timeout=PROMPT + 15)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, rest
    assert "cancelled" in rest
    assert not out.exists() and not [p for p in os.listdir(tmp_path) if p.startswith("out.ply")]
