"""The modal Scatter operator in a real window (Xvfb): runs, applies, and Esc cancels with the
scene unchanged. Needs Blender's executable and xvfb-run (Debian package xvfb): a missing
xvfb-run fails; tests/blender/run.sh deselects these tests in bpy runs (no window there)."""

import json
import os
import shutil
import subprocess

import pytest

from conftest import IS_BPY_MODULE

HERE = os.path.dirname(os.path.abspath(__file__))


def _xvfb_run():
    assert not IS_BPY_MODULE, "windowed tests need Blender's executable, not the bpy module"
    path = shutil.which("xvfb-run")
    assert path, "xvfb-run not found: install the Debian package xvfb (scripts/install_deps.sh)"
    return path


def run_windowed(script, marker, *options, timeout=600):
    """Run a session script of this folder in a windowed Blender under Xvfb; returns the JSON
    after its last ``marker`` line on stdout, and the finished process."""
    cmd = [_xvfb_run(), "-a", "-s", "-screen 0 1280x800x24",
           os.environ.get("BLENDER", "blender"), "--factory-startup"] + list(options) + \
        ["-P", os.path.join(HERE, script)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    lines = [l for l in proc.stdout.splitlines() if l.startswith(marker + " ")]
    assert lines, (proc.returncode, proc.stdout[-2000:], proc.stderr[-2000:])
    return json.loads(lines[-1][len(marker) + 1:]), proc


@pytest.mark.windowed
def test_modal_operator_runs_and_esc_cancels():
    result, proc = run_windowed("modal_session.py", "MODAL_RESULT", "--enable-event-simulate")
    assert result["ok"], result
    first, second = result["log"][0], result["log"][-1]
    assert not first["cancelled"] and first["error"] is None
    assert second["cancelled"] and second["fraction"] < 1.0
    assert proc.returncode == 0


@pytest.mark.windowed
def test_panels_draw_without_errors():
    result, proc = run_windowed("panel_session.py", "PANEL_RESULT", timeout=300)
    assert {"CAPSCATTER_PT_scatter", "CAPSCATTER_PT_groups",
            "CAPSCATTER_PT_run"} <= set(result["drawn"]), result
    assert "not found" in result["load_error"]
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout, proc.stderr[-3000:]


@pytest.mark.windowed
def test_modal_jobs_one_per_source_and_deleted_surface():
    cmd = [_xvfb_run(), "-a", "-s", "-screen 0 1280x800x24",
           os.environ.get("BLENDER", "blender"), "--factory-startup",
           "-P", os.path.join(HERE, "job_session.py")]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    lines = [l for l in proc.stdout.splitlines() if l.startswith("JOB_RESULT ")]
    assert lines, (proc.returncode, proc.stdout[-2000:], proc.stderr[-2000:])
    result = json.loads(lines[-1][len("JOB_RESULT "):])
    assert result["ok"], result
    out = proc.stdout
    assert "Error: 'Ground' is being scattered already" in out, out[-2000:]
    assert out.count("Info: Scattered") == 1, out[-2000:]
    assert "Traceback" not in proc.stderr + out and "ReferenceError" not in proc.stderr + out, \
        proc.stderr[-3000:]
    assert proc.returncode == 0
