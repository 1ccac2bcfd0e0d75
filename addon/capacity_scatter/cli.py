# SPDX-License-Identifier: GPL-2.0-or-later
"""Command-line scatter in background Blender.

    blender -c capacity_scatter --blend scene.blend --object Terrain --count 5000 \\
        --density vgroup:Clearing --feature-size 1 --group Rock_small:3000:1 --group Rock_big::4 \\
        --feature-sharp --seed 3 \\
        --output out.blend                        (4.2+, the add-on enabled: a command it registers)
    blender -b scene.blend -P <addon>/capacity_scatter/cli.py -- --object Terrain ... \\
        --output out.blend                        (any version; the add-on need not be enabled)

    blender -b scene.blend -P cli.py -- --object Terrain --export-surface terrain.off
    capscatter sample terrain.off -n 5000 --groups 1:3000,4:2000 -o samples.ply
    blender -b scene.blend -P cli.py -- --object Terrain --import-samples samples.ply \\
        --group Rock_small::1 --group Rock_big::4 --output out.blend
                                                  (sampling elsewhere: exchange.py)

Exit status: 0 on success, 2 on bad arguments or a failed scatter (a one-line message on stderr).
The output file is written atomically (a temporary file in the same folder, then renamed).
"""

import argparse
import importlib
import importlib.util
import os
import sys

COMMAND = "capacity_scatter"
PACKAGE = "capacity_scatter"


def _import_addon():
    """The add-on package this file belongs to, found without touching sys.path: the parent
    package when imported as its submodule (``bl_ext.<repo>.capacity_scatter`` for an extension,
    ``capacity_scatter`` for a legacy add-on); when run as a script (-P), the package already
    imported from this folder (an enabled add-on), else this folder imported as
    ``capacity_scatter``."""
    package = globals().get("__package__")
    if package:
        return importlib.import_module(package)
    here = os.path.dirname(os.path.realpath(__file__))
    init = os.path.join(here, "__init__.py")
    for mod in list(sys.modules.values()):
        path = getattr(mod, "__file__", None)
        if path and os.path.realpath(path) == init:
            return mod
    other = sys.modules.get(PACKAGE)
    if other is not None:
        raise ImportError("another %s is loaded (%s): run the cli.py beside it"
                          % (PACKAGE, getattr(other, "__file__", "?")))
    spec = importlib.util.spec_from_file_location(PACKAGE, init,
                                                  submodule_search_locations=[here])
    mod = importlib.util.module_from_spec(spec)
    sys.modules[PACKAGE] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[PACKAGE]
        raise
    return mod


def _argv():
    argv = sys.argv
    return argv[argv.index("--") + 1:] if "--" in argv else []


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        sys.stderr.write("capacity_scatter: error: %s\n" % message)
        sys.stderr.flush()
        sys.exit(2)


def build_parser(prog="blender -b scene.blend -P cli.py --"):
    p = _Parser(
        prog=prog,
        description="Scatter capacity-constrained blue-noise instances on a mesh object of the "
                    "open .blend and save the result.",
        epilog="Groups: --group INSTANCE[:COUNT[:CAPACITY]] where INSTANCE names an object or a "
               "collection; COUNT may be empty (then the rest of --count is split evenly) or a "
               "coverage in percent (30%: the instances' footprints cover 30% of the surface); "
               "CAPACITY may be 'footprint' (the instance's footprint; the default with a "
               "coverage). "
               "Without --group only the points are made.")
    p.add_argument("--blend", default=None, metavar="FILE",
                   help="the .blend file to open first (default: the open file)")
    p.add_argument("--object", required=True, help="name of the mesh object to scatter on")
    p.add_argument("--surface", action="append", default=[], metavar="NAME",
                   help="another mesh object, or a collection of them, scattered with "
                   "--object as one surface (repeatable; one collection at most)")
    p.add_argument("--count", type=int, help="total number of samples (optional when every "
                   "group has a count)")
    p.add_argument("--density", default=None, metavar="KIND:NAME",
                   help="vgroup:NAME (vertex group) or color:NAME (color attribute)")
    p.add_argument("--channel", default="VALUE", choices=["VALUE", "R", "G", "B", "A"],
                   help="color channel for --density color:NAME (default VALUE = max RGB)")
    p.add_argument("--exponent", type=float, default=1.0, help="density contrast exponent")
    p.add_argument("--invert", action="store_true", help="use 1 - painted value")
    p.add_argument("--feature-size", type=float, default=0.0, metavar="S",
                   help="the panel's Adaptive factor: the density times the adaptive density "
                        "from the local feature size, (lfs_min / lfs)^(2 S), S in [0, 2] "
                        "(default 0 = off; 1 = the paper's 1 / lfs^2)")
    p.add_argument("--feature-sharp", action="store_true",
                   help="keep samples on the edges marked Sharp (feature curves; every corner "
                        "of a curve holds a sample)")
    p.add_argument("--feature-angle", type=float, default=None, metavar="DEG",
                   help="keep samples on the edges whose faces' normals differ by more than "
                        "DEG degrees, in [0, 180]")
    p.add_argument("--feature-boundary", action="store_true",
                   help="keep samples on the open boundary's edges")
    p.add_argument("--group", action="append", default=[], metavar="INSTANCE[:COUNT[:CAP]]",
                   help="a capacity group (repeatable)")
    p.add_argument("--scale", type=float, nargs=2, default=None, metavar=("MIN", "MAX"),
                   help="random scale range for all groups")
    p.add_argument("--footprint", action="store_true",
                   help="scale instances to their cell's footprint")
    p.add_argument("--no-align", action="store_true", help="do not align instances to normals")
    p.add_argument("--spin", type=float, default=1.0, help="random spin, fraction of a turn")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tolerance", type=float, default=None,
                   help="max relative capacity error (library default 1e-4)")
    p.add_argument("--max-rounds", type=int, default=None)
    p.add_argument("--display", default="FULL", choices=["FULL", "BOUNDS", "POINTS"])
    p.add_argument("--display-percentage", type=float, default=100.0,
                   help="share of the instances the viewport shows, in percent")
    p.add_argument("--camera-culling", default="NONE", choices=["NONE", "VIEWPORT", "ALWAYS"],
                   help="hide instances outside the scene camera's view (VIEWPORT: in the "
                        "viewport only, ALWAYS: in renders too)")
    p.add_argument("--camera-margin", type=float, default=None,
                   help="how far beyond the camera's view culling keeps instances, a fraction "
                        "of the view's size (default 0.1)")
    p.add_argument("--output", default=None, help="the .blend file to write (required, except "
                   "with --export-surface)")
    p.add_argument("--export-surface", default=None, metavar="FILE.off|FILE.ply",
                   help="only write the evaluated surface of --object as ASCII OFF (the "
                   "object's frame: world axes and scale, origin at its origin) for `capscatter "
                   "sample` or `python -m capscatter_tiles`, and exit; with --density or "
                   "--feature-size a PLY with the vertex property 'density' (for capscatter "
                   "sample --density density)")
    p.add_argument("--import-samples", default=None, metavar="FILE.ply",
                   help="instead of sampling, make the samples of a `capscatter sample` or "
                   "capscatter_tiles PLY of that surface the result (its group k is the k-th "
                   "--group; their capacities must match the file's; --density and its "
                   "options as the surface was exported)")
    return p


# Sampling options that --import-samples does not take (the file holds the samples).
# What an import cannot honour: the file holds the samples (and the import shows them all).
_SAMPLING_ONLY = (("surface", "--surface"), ("count", "--count"), ("tolerance", "--tolerance"),
                  ("max_rounds", "--max-rounds"), ("feature_sharp", "--feature-sharp"),
                  ("feature_angle", "--feature-angle"), ("feature_boundary", "--feature-boundary"),
                  ("display_percentage", "--display-percentage"),
                  ("camera_culling", "--camera-culling"), ("camera_margin", "--camera-margin"))


def parse_group(text):
    parts = text.split(":")
    if len(parts) > 3 or not parts[0]:
        raise ValueError("bad --group %r: expected INSTANCE[:COUNT[:CAPACITY]]" % text)
    g = {"instance": parts[0], "name": parts[0]}
    if len(parts) > 1 and parts[1] != "":
        try:
            if parts[1].endswith("%"):
                g["coverage"] = float(parts[1][:-1]) / 100.0
            else:
                g["count"] = int(parts[1])
        except ValueError:
            raise ValueError("bad count in --group %r" % text) from None
    if len(parts) > 2 and parts[2] != "":
        if parts[2].lower() == "footprint":
            g["capacity"] = "footprint"
        else:
            try:
                g["capacity"] = float(parts[2])
            except ValueError:
                raise ValueError("bad capacity in --group %r" % text) from None
    return g


def parse_density(text):
    if text is None:
        return None
    kind, sep, name = text.partition(":")
    kind = kind.lower()
    if not sep or not name or kind not in {"vgroup", "vertex_group", "color"}:
        raise ValueError("bad --density %r: expected vgroup:NAME or color:NAME" % text)
    return ("VERTEX_GROUP" if kind in {"vgroup", "vertex_group"} else "COLOR", name)


def save_atomic(bpy, cs, output):
    """Save the open file as a copy at ``output`` atomically (sample_files.replace_atomically)."""
    def save(tmp):
        result = bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True, check_existing=False)
        if "FINISHED" not in result or not os.path.isfile(tmp):
            raise OSError("Blender could not write %s" % tmp)
    return cs.sample_files.replace_atomically(output, save, suffix=".blend")


def main(argv=None, prog=None):
    parser = build_parser(*([prog] if prog else []))
    args = parser.parse_args(_argv() if argv is None else argv)
    import bpy
    cs = _import_addon()

    def fail(msg):
        sys.stderr.write("capacity_scatter: error: %s\n" % msg)
        sys.stderr.flush()
        sys.exit(2)

    if args.export_surface is not None and args.import_samples is not None:
        fail("give --export-surface or --import-samples, not both")
    if args.output is None and args.export_surface is None:
        fail("the following arguments are required: --output")
    if args.output is not None and not args.output.lower().endswith(".blend"):
        fail("--output must be a .blend file, not '%s'" % args.output)
    if args.import_samples is not None:
        given = [flag for key, flag in _SAMPLING_ONLY
                 if getattr(args, key) != parser.get_default(key)]
        if given:
            fail("--import-samples takes no %s: the file holds the samples" % ", ".join(given))
    if args.blend is not None:
        if not os.path.isfile(args.blend):
            fail("no file %s" % args.blend)
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
        except RuntimeError as ex:
            fail("could not open %s: %s" % (args.blend, ex))

    obj = bpy.data.objects.get(args.object)
    if obj is None:
        fail("no object named '%s' in %s (objects: %s)" % (
            args.object, bpy.data.filepath or "the startup scene",
            ", ".join(sorted(o.name for o in bpy.data.objects)[:20]) or "none"))
    surfaces = []
    for name in args.surface:
        found = bpy.data.objects.get(name) or bpy.data.collections.get(name)
        if found is None:
            fail("--surface '%s' is neither an object nor a collection" % name)
        surfaces.append(found)
    try:
        groups = [parse_group(g) for g in args.group] or None
        density = parse_density(args.density)
    except ValueError as ex:
        fail(str(ex))
    if groups:
        for g in groups:
            g["align_to_normal"] = not args.no_align
            g["random_spin"] = args.spin
            g["scale_to_footprint"] = args.footprint
            if args.scale:
                g["scale"] = tuple(args.scale)
    density_options = dict(density_channel=args.channel, density_exponent=args.exponent,
                           density_invert=args.invert, density_feature_size=args.feature_size)
    if args.export_surface is not None:
        try:
            info = cs.export_surface(obj, args.export_surface, density, **density_options)
        except cs.ScatterError as ex:
            fail(str(ex))
        print("capacity_scatter: '%s': %d vertices, %d triangles, area %.9g -> %s"
              % (obj.name, info["vertices"], info["triangles"], info["area"], info["path"]))
        return 0
    try:
        if args.import_samples is not None:
            points = cs.import_samples(obj, args.import_samples, groups=groups,
                                       density=density, seed=args.seed, display=args.display,
                                       **density_options)
        else:
            points = cs.scatter(obj, count=args.count, density=density, groups=groups,
                                seed=args.seed, density_channel=args.channel,
                                density_exponent=args.exponent, density_invert=args.invert,
                                density_feature_size=args.feature_size,
                                feature_sharp=args.feature_sharp,
                                feature_angle=args.feature_angle,
                                feature_boundary=args.feature_boundary,
                                tolerance=args.tolerance, max_rounds=args.max_rounds,
                                display=args.display,
                                display_percentage=args.display_percentage,
                                camera_culling=args.camera_culling,
                                camera_margin=args.camera_margin, surfaces=surfaces)
    except cs.ScatterError as ex:
        fail(str(ex))
    try:
        out = save_atomic(bpy, cs, args.output)
    except (OSError, RuntimeError) as ex:
        fail("could not save %s: %s" % (args.output, ex))
    print("capacity_scatter: %d samples on '%s' -> object '%s', saved %s"
          % (len(points.data.vertices), obj.name, points.name, out))
    return 0


def command(argv):
    """``blender -c capacity_scatter ARGS``: the exit status of main()."""
    try:
        return main(list(argv), prog="blender -c %s" % COMMAND)
    except SystemExit as ex:
        return ex.code if isinstance(ex.code, int) else (0 if ex.code is None else 2)


if __name__ == "__main__":
    main()
