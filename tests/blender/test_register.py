"""The add-on enables and disables cleanly, twice in a row."""

import bpy
import pytest

import capacity_scatter as cs


def _registered():
    return (hasattr(bpy.types.Object, "capacity_scatter")
            and hasattr(bpy.types, "CAPSCATTER_PT_scatter")
            and hasattr(bpy.types, "CAPSCATTER_UL_groups")
            and hasattr(bpy.types, "CAPACITY_SCATTER_OT_scatter"))


def test_register_unregister_twice():
    assert _registered()
    for _ in range(2):
        cs.unregister()
        assert not hasattr(bpy.types.Object, "capacity_scatter")
        assert not hasattr(bpy.types, "CAPSCATTER_PT_scatter")
        cs.register()
        assert _registered()


def test_addon_utils_enable_disable_twice(tmp_path):
    import addon_utils
    import os
    import sys
    addon_dir = os.path.dirname(os.path.dirname(cs.__file__))
    # addon_utils finds add-ons on the script paths; the test tree's add-on is already
    # imported as `capacity_scatter`, so unregister our registration first.
    cs.unregister()
    try:
        paths = addon_utils.paths()
        assert any(True for _ in paths)
        for _ in range(2):
            mod = addon_utils.enable("capacity_scatter", default_set=False, handle_error=None)
            assert mod is sys.modules["capacity_scatter"]
            assert _registered()
            addon_utils.disable("capacity_scatter", default_set=False, handle_error=None)
            assert not hasattr(bpy.types.Object, "capacity_scatter")
    finally:
        cs.register()
    assert addon_dir


def test_refuses_blender_4_0_and_4_1(monkeypatch):
    v = cs.versions
    assert "not on Blender 4.0.2" in v.unsupported_reason((4, 0, 2))
    assert "not on Blender 4.1.1" in v.unsupported_reason((4, 1, 1))
    assert "not on Blender 3.3.0" in v.unsupported_reason((3, 3, 0))
    for ok in ((3, 4, 1), (3, 6, 5), (4, 2, 0), (4, 5, 17), (5, 0, 1)):
        assert v.unsupported_reason(ok) == ""
    # register() asks it about the running Blender: refused, nothing gets registered.
    this = tuple(bpy.app.version)
    cs.unregister()
    try:
        monkeypatch.setattr(v, "REFUSED", (this, this[:2] + (this[2] + 1,)))
        with pytest.raises(RuntimeError, match="not on Blender %d.%d.%d" % this):
            cs.register()
        assert not hasattr(bpy.types.Object, "capacity_scatter")
        assert not hasattr(bpy.types, "CAPSCATTER_PT_scatter")
    finally:
        monkeypatch.undo()
        cs.register()
    assert _registered()
