"""The sidebar panel at Blender's default sidebar width (windowed, under Xvfb): every text fits
the room Blender gives it (see panel_fit_session.py), and no list row holds a number field."""

import pytest

from test_modal import run_windowed


@pytest.mark.windowed
def test_panel_texts_fit_the_default_sidebar_width():
    result, proc = run_windowed("panel_fit_session.py", "PANEL_FIT", timeout=300)
    assert result["width"] > 100          # the sidebar was open
    assert len(result["seen"]) > 100      # every panel drew its texts in every state
    assert result["problems"] == []
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
