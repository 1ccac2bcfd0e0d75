"""The sidebar panel at Blender's default sidebar width (windowed, under Xvfb): every text fits
the room Blender gives it (see panel_fit_session.py), and no list row holds a number field."""

import json
import os
import subprocess

import pytest

from test_modal import _xvfb_run

HERE = os.path.dirname(os.path.abspath(__file__))


@pytest.mark.windowed
def test_panel_texts_fit_the_default_sidebar_width():
    cmd = [_xvfb_run(), "-a", "-s", "-screen 0 1280x800x24",
           os.environ.get("BLENDER", "blender"), "--factory-startup",
           "-P", os.path.join(HERE, "panel_fit_session.py")]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    lines = [l for l in proc.stdout.splitlines() if l.startswith("PANEL_FIT ")]
    assert lines, (proc.returncode, proc.stdout[-2000:], proc.stderr[-2000:])
    result = json.loads(lines[-1][len("PANEL_FIT "):])
    assert result["width"] > 100          # the sidebar was open
    assert len(result["seen"]) > 100      # every panel drew its texts in every state
    assert result["problems"] == []
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
