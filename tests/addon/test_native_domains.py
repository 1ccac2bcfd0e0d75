"""The parameter table (parameters.py) and the native side agree: at every bound of every
sampler option, a value the table accepts is accepted by the C ABI (capscatter_sample) and by
the native CLI (capscatter sample), and a value it rejects is rejected by both as a bad argument.

Uses $CAPSCATTER_BUILD/lib/libcapscatter.so and $CAPSCATTER_BUILD/bin/capscatter
(CAPSCATTER_BUILD defaults to <repo>/build)."""

import math
import os
import subprocess

import pytest

from conftest import ROOT

BUILD = os.environ.get("CAPSCATTER_BUILD", os.path.join(ROOT, "build"))
LIB = os.path.join(BUILD, "lib", "libcapscatter.so")
CLI = os.path.join(BUILD, "bin", "capscatter")
os.environ.setdefault("CAPSCATTER_LIBRARY", LIB)

from capacity_scatter import native  # noqa: E402
from capacity_scatter import parameters as P  # noqa: E402

FLAGS = {"seed": "--seed", "tolerance": "--tolerance", "max_rounds": "--max-rounds",
         "threads": "--threads"}
VERTICES = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
TRIANGLES = [(0, 1, 2), (0, 2, 3)]


def _bounds(param):
    """(value, inside the table's domain?) just at and just beyond each bound."""
    out = []
    for bound, is_open, away in ((param.lo, param.lo_open, -math.inf),
                                 (param.hi, param.hi_open, math.inf)):
        if bound is None:
            continue
        if param.kind is int:
            out += [(bound, True), (bound + (1 if away > 0 else -1), False)]
        else:
            inward = math.nextafter(bound, -away)
            out += [(bound, not is_open), (inward, True)]
            if not is_open:
                out.append((math.nextafter(bound, away), False))
            else:
                out.append((bound + (1.0 if away > 0 else -1.0), False))
    if param.automatic is not None:
        out.append((None, True))
    return out


def _cases():
    return [(p, v, inside) for p in P.SAMPLER_OPTIONS for v, inside in _bounds(p)]


def _id(case):
    p, v, inside = case
    return "%s=%r-%s" % (p.name, v, "in" if inside else "out")


@pytest.fixture(scope="module")
def mesh():
    assert os.path.exists(LIB), "%s not built (set CAPSCATTER_BUILD)" % LIB
    assert native.load() is not None, native.load_error()
    m = native.Mesh(VERTICES, TRIANGLES)
    yield m
    m.close()


def _table_accepts(param, value):
    try:
        param.check(value)
        return True
    except P.ScatterError:
        return False


@pytest.mark.parametrize("case", _cases(), ids=[_id(c) for c in _cases()])
def test_c_abi_domain_matches_the_table(mesh, case):
    param, value, inside = case
    assert _table_accepts(param, value) == inside
    # The C struct spells "automatic" (None) as -1, so its first value below the domain is -2.
    c_value = value
    if param.automatic is not None:
        c_value = -1 if value is None else (-2 if value == -1 else value)
    kw = {param.name: c_value}
    if param.name != "seed":
        kw.setdefault("seed", 1)
    try:
        native.sample(mesh, [3], **kw)
        accepted = True
    except native.NativeError as ex:
        bad_argument = ex.status == 1 and param.name in str(ex)
        assert bad_argument or inside, (param.name, c_value, ex.status, str(ex))
        accepted = not bad_argument
    assert accepted == inside, (param.name, c_value)


@pytest.fixture(scope="module")
def mesh_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("mesh") / "square.off"
    lines = ["OFF", "%d %d 0" % (len(VERTICES), len(TRIANGLES))]
    lines += ["%g %g %g" % v for v in VERTICES] + ["3 %d %d %d" % t for t in TRIANGLES]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("case", [c for c in _cases() if c[1] is not None],
                         ids=[_id(c) for c in _cases() if c[1] is not None])
def test_native_cli_domain_matches_the_table(mesh_file, tmp_path, case):
    param, value, inside = case
    assert os.path.exists(CLI), "%s not built (set CAPSCATTER_BUILD)" % CLI
    text = repr(value) if isinstance(value, float) else str(value)
    proc = subprocess.run([CLI, "sample", str(mesh_file), "-n", "3", FLAGS[param.name], text,
                           "-o", str(tmp_path / "out.ply")],
                          capture_output=True, text=True, timeout=120)
    rejected = proc.returncode != 0 and "must be" in proc.stderr
    assert rejected != inside, (param.name, value, proc.returncode, proc.stderr)
    if inside and param.name != "tolerance":
        assert proc.returncode == 0, proc.stderr


def test_defaults_match_the_library(mesh):
    import ctypes
    opts = native.SamplerOptions()
    native.load().capscatter_sampler_options_defaults(ctypes.byref(opts))
    assert opts.seed == P.SEED.default
    assert opts.tolerance == P.TOLERANCE.default
    assert opts.max_rounds == -1 and P.MAX_ROUNDS.automatic is not None
    assert opts.threads == P.THREADS.default
    assert bool(opts.randomness) == P.RANDOMNESS_DEFAULT
