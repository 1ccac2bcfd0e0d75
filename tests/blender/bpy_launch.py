"""What `blender -b [FILE.blend] -P SCRIPT [-- ARGS]` does, for PyPI's bpy module (which has no
blender executable):

    python bpy_launch.py [FILE.blend] -P SCRIPT [-- ARGS]

Opens FILE.blend when given, runs SCRIPT as __main__ with sys.argv = [SCRIPT, "--", ARGS...]
(scripts read their arguments after "--", as under Blender) and exits with the script's status:
0, its SystemExit code, or 1 on an uncaught exception (Blender's --python-exit-code 1)."""
import os
import runpy
import sys
import traceback


def _split(argv):
    rest = []
    if "--" in argv:
        i = argv.index("--")
        argv, rest = argv[:i], argv[i + 1:]
    blend, script, i = None, None, 0
    while i < len(argv):
        if argv[i] == "-P" and i + 1 < len(argv):
            script = argv[i + 1]
            i += 2
        elif argv[i].endswith(".blend") and blend is None and script is None:
            blend = argv[i]
            i += 1
        else:
            sys.exit("bpy_launch: unexpected argument %r" % argv[i])
    if script is None:
        sys.exit("bpy_launch: usage: bpy_launch.py [FILE.blend] -P SCRIPT [-- ARGS]")
    return blend, script, rest


def main():
    blend, script, rest = _split(sys.argv[1:])
    import bpy
    if blend is not None:
        bpy.ops.wm.open_mainfile(filepath=blend)
    sys.argv = [script, "--"] + rest
    code = 0
    try:
        runpy.run_path(script, run_name="__main__")
    except SystemExit as ex:
        code = ex.code if isinstance(ex.code, int) else (0 if ex.code is None else 1)
        if not isinstance(ex.code, (int, type(None))):
            sys.stderr.write("%s\n" % ex.code)
    except BaseException:
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    main()
