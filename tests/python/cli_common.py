"""cli_common.py -- what the CLI tests share: where the build is, running the CLI, CGAL's sample
meshes (extracted at run time from Debian's libcgal-demo), an OFF writer and random surface points.

The CLI is $CAPSCATTER_BUILD/bin/capscatter (CAPSCATTER_BUILD defaults to <repo>/build)."""

import ctypes as C
import os
import subprocess
import tarfile

import numpy as np

import rpd_reference as ref

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
BUILD = os.environ.get("CAPSCATTER_BUILD", os.path.join(REPO, "build"))
CLI = os.path.join(BUILD, "bin", "capscatter")
LIB = os.path.join(BUILD, "lib", "libcapscatter.so")
CGAL_DATA = "/usr/share/doc/libcgal-dev/data.tar.gz"


def run(*args, check=False):
    """Run `capscatter ARGS`; with check, a non-zero exit fails the test with its stderr."""
    assert os.path.exists(CLI), f"{CLI} not built (set CAPSCATTER_BUILD)"
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=300)
    if check and p.returncode != 0:
        raise AssertionError(f"capscatter {' '.join(map(str, args))} failed: {p.stderr}")
    return p


def load_library():
    """libcapscatter.so through ctypes, with the signatures every ABI test needs (mesh handles and
    the error message); tests add those of the functions they call."""
    assert os.path.exists(LIB), f"{LIB} not built (set CAPSCATTER_BUILD)"
    L = C.CDLL(LIB)
    dp, ip = C.POINTER(C.c_double), C.POINTER(C.c_int32)
    L.capscatter_mesh_create.argtypes = [dp, C.c_int32, ip, C.c_int32, dp, C.POINTER(C.c_void_p)]
    L.capscatter_mesh_free.argtypes = [C.c_void_p]
    L.capscatter_last_error.restype = C.c_char_p
    return L


def cgal_mesh(directory, name):
    """Extract data/meshes/NAME from CGAL's sample data into directory; returns its path."""
    with tarfile.open(CGAL_DATA) as t:
        t.extract(f"data/meshes/{name}", directory)
    return str(os.path.join(directory, "data", "meshes", name))


def write_off(path, V, F):
    """ASCII OFF with full double precision; F rows may be polygons."""
    with open(path, "w") as f:
        f.write(f"OFF\n{len(V)} {len(F)} 0\n")
        for v in V:
            f.write("%.17g %.17g %.17g\n" % tuple(v))
        for t in F:
            f.write(f"{len(t)} " + " ".join(map(str, t)) + "\n")


def surface_points(V, F, n, rng, rho=None, offset=0.0):
    """n points on the mesh, uniform by area (by mass when rho is given), optionally displaced
    by Gaussian noise of standard deviation `offset` (sites off the surface)."""
    a = ref._face_areas(V, F)
    if rho is not None:
        a = a * rho[F].mean(axis=1)
    t = rng.choice(len(F), n, p=a / a.sum())
    u = rng.random((n, 2))
    flip = u.sum(axis=1) > 1
    u[flip] = 1 - u[flip]
    P = V[F[t, 0]] * (1 - u.sum(axis=1))[:, None] + V[F[t, 1]] * u[:, :1] + V[F[t, 2]] * u[:, 1:]
    return P + offset * rng.standard_normal((n, 3)) if offset else P


def grid_mesh(n, size=1.0):
    """Flat n x n grid of side `size` in the z = 0 plane, two triangles per square."""
    xs, ys = np.meshgrid(np.linspace(0, size, n), np.linspace(0, size, n))
    V = np.stack([xs.ravel(), ys.ravel(), np.zeros(n * n)], 1)
    F = [(j * n + i, j * n + i + 1, (j + 1) * n + i + 1) for j in range(n - 1) for i in range(n - 1)]
    F += [(j * n + i, (j + 1) * n + i + 1, (j + 1) * n + i) for j in range(n - 1) for i in range(n - 1)]
    return V, np.array(F)
