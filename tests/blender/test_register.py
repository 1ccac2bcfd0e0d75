"""The add-on enables and disables cleanly, twice in a row."""

import bpy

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
