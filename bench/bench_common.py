"""bench_common.py -- shared helpers of the benchmark suite (paths, meshes, densities, running a
command with its time and peak memory, metrics through `capscatter metrics --json`).

Meshes come from Debian's CGAL data (libcgal-dev ships /usr/share/doc/libcgal-dev/data.tar.gz,
the same files as libcgal-demo's examples); they are extracted at run time into
bench/results/tmp/ and never committed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tarfile
import time

import numpy as np

BENCH = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(BENCH)
sys.path.insert(0, os.path.join(REPO, "tests", "python"))
import rpd_reference as ref  # noqa: E402  (plain OFF/PLY I/O; the bench never uses its RPD)

BUILD = os.environ.get("CAPSCATTER_BUILD", os.path.join(REPO, "build"))
CLI = os.path.join(BUILD, "bin", "capscatter")
LIB = os.path.join(BUILD, "lib", "libcapscatter.so")
RESULTS = os.path.join(BENCH, "results")
TMP = os.path.join(RESULTS, "tmp")
CGAL_DATA = "/usr/share/doc/libcgal-dev/data.tar.gz"
PYTHON = "/usr/bin/python3"
GNU_TIME = "/usr/bin/time"


class BenchError(RuntimeError):
    pass


def require_cli(command):
    """Fail clearly if the CLI is missing or lacks `command`."""
    if not os.path.exists(CLI):
        raise BenchError(f"{CLI} does not exist: build first (README), or set CAPSCATTER_BUILD")
    p = subprocess.run([CLI, command, "--help"], capture_output=True, text=True)
    if p.returncode != 0:
        raise BenchError(f"this capscatter CLI lacks a working '{command}' command: "
                         f"{(p.stderr or p.stdout).strip()}")


def mesh_file(name):
    """Path of data/meshes/<name>.off, extracted from CGAL's data on first use."""
    os.makedirs(TMP, exist_ok=True)
    out = os.path.join(TMP, "data", "meshes", name + ".off")
    if not os.path.exists(out):
        if not os.path.exists(CGAL_DATA):
            raise BenchError(f"{CGAL_DATA} missing: install libcgal-dev (scripts/setup.sh)")
        with tarfile.open(CGAL_DATA) as t:
            t.extract(f"data/meshes/{name}.off", TMP)
    return out


def painted_density(V):
    """A smooth 'painted' density: 0.1 + bands along a fixed oblique direction times a soft
    blob; ratio max/min about 10. Deterministic function of the vertex position."""
    lo, hi = V.min(axis=0), V.max(axis=0)
    ext = float((hi - lo).max())
    u = (V - lo) / ext
    d = np.array([0.8, 0.5, 0.33])
    d /= np.linalg.norm(d)
    bands = 0.5 + 0.5 * np.sin(2 * np.pi * 1.5 * (u @ d))
    blob = np.exp(-(((u - 0.5 * (hi - lo) / ext) ** 2).sum(axis=1)) / (2 * 0.3 ** 2))
    return 0.1 + bands * blob


class Case:
    """A mesh with a density: files for the CLI (PLY with a 'density' property, or the OFF when
    uniform) and for Blender (npz)."""

    def __init__(self, mesh, density, V=None, F=None):
        """mesh: a CGAL data mesh name, or any name with its arrays V, F (written as OFF)."""
        self.mesh, self.density = mesh, density
        if V is None:
            off = mesh_file(mesh)
            self.V, self.F = ref.read_off(off)
        else:
            os.makedirs(TMP, exist_ok=True)
            off = os.path.join(TMP, mesh + ".off")
            self.V, self.F = np.asarray(V, float), np.asarray(F, np.int64)
            with open(off, "w") as f:
                f.write(f"OFF\n{len(self.V)} {len(self.F)} 0\n")
                np.savetxt(f, self.V, fmt="%.17g")
                np.savetxt(f, np.c_[np.full(len(self.F), 3), self.F], fmt="%d")
        if density == "uniform":
            self.rho = np.ones(len(self.V))
            self.path, self.density_args = off, []
        else:
            self.rho = painted_density(self.V).astype(np.float32).astype(float)
            self.path = os.path.join(TMP, f"{mesh}_{density}.ply")
            if not os.path.exists(self.path) or V is not None:
                ref.write_ply_points(self.path, [("x", "double", self.V[:, 0]), ("y", "double", self.V[:, 1]),
                                                 ("z", "double", self.V[:, 2]),
                                                 ("density", "float", self.rho)], faces=self.F)
            self.density_args = ["--density", "density"]
        self.npz = os.path.join(TMP, f"{mesh}_{density}.npz")
        if not os.path.exists(self.npz) or V is not None:
            np.savez(self.npz, V=self.V, F=self.F, rho=self.rho)
        self.area = ref.mesh_area(self.V, self.F)

    @property
    def tag(self):
        return f"{self.mesh}_{self.density}"


def run_measured(cmd, timeout=3600, env=None):
    """Run cmd (in the environment `env`, default this process's); return dict(wall, peak_rss_mb,
    returncode, stdout, stderr).

    Peak memory is GNU time's %M (maximum resident set size of the command, Debian package
    `time`). Not os.wait4 on a child of this process: Linux carries the high-water mark of the
    forked Python image over exec, so every child would report at least this interpreter's
    size. Output goes through files, so no pipe must be drained meanwhile."""
    os.makedirs(TMP, exist_ok=True)
    if not os.path.exists(GNU_TIME):
        raise BenchError(f"{GNU_TIME} missing (Debian package 'time')")
    rss_file = os.path.join(TMP, f"rss_{os.getpid()}.txt")
    fo = open(os.path.join(TMP, f"stdout_{os.getpid()}.txt"), "w+")
    fe = open(os.path.join(TMP, f"stderr_{os.getpid()}.txt"), "w+")
    t0 = time.perf_counter()
    p = subprocess.Popen([GNU_TIME, "-f", "%M", "-o", rss_file, *[str(c) for c in cmd]],
                         stdout=fo, stderr=fe, text=True, env=env)
    try:
        p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
        raise BenchError(f"timeout after {timeout}s: {' '.join(map(str, cmd))}")
    wall = time.perf_counter() - t0
    fo.seek(0)
    fe.seek(0)
    out, err = fo.read(), fe.read()
    fo.close()
    fe.close()
    rss = None
    try:
        with open(rss_file) as f:
            rss = float(f.read().strip().splitlines()[-1]) / 1024.0
    except (OSError, ValueError, IndexError):
        pass
    return dict(wall=wall, returncode=p.returncode, stdout=out, stderr=err, peak_rss_mb=rss)


def check(res, what):
    if res["returncode"] != 0:
        raise BenchError(f"{what} failed (exit {res['returncode']}): {res['stderr'].strip()[-500:]}")
    return res


def metrics(case, samples_path):
    """`capscatter metrics --json` of a point file on the case's mesh."""
    p = subprocess.run([CLI, "metrics", case.path, samples_path, "--json", *case.density_args],
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise BenchError(f"capscatter metrics failed: {p.stderr.strip()}")
    return json.loads(p.stdout)


def sample_by_density(V, F, rho, n, rng, return_faces=False):
    """n i.i.d. points with probability proportional to the (linear) density: a triangle by its
    mass, then a point inside by rejection against the linear density (exact)."""
    a = ref._face_areas(V, F)
    fm = a * rho[F].mean(axis=1)
    out = np.empty((0, 3))
    out_f = np.empty(0, dtype=np.int64)
    while len(out) < n:
        m = 2 * (n - len(out)) + 16
        t = rng.choice(len(F), m, p=fm / fm.sum())
        u = rng.random((m, 2))
        flip = u.sum(axis=1) > 1
        u[flip] = 1 - u[flip]
        l0 = 1 - u.sum(axis=1)
        r = rho[F[t]]
        dens = l0 * r[:, 0] + u[:, 0] * r[:, 1] + u[:, 1] * r[:, 2]
        keep = rng.random(m) * r.max(axis=1) <= dens
        P = (V[F[t, 0]] * l0[:, None] + V[F[t, 1]] * u[:, :1] + V[F[t, 2]] * u[:, 1:])[keep]
        out = np.vstack([out, P])
        out_f = np.concatenate([out_f, t[keep]])
    return (out[:n], out_f[:n]) if return_faces else out[:n]


def git_commit():
    """The checkout's commit (short), or "" outside a git checkout."""
    return subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True).stdout.strip()


def machine():
    """A one-line description of this machine."""
    model = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = f", {int(line.split()[1]) / 1024 / 1024:.0f} GiB RAM"
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores{mem}"


def save_json(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1, sort_keys=True)
    os.replace(tmp, path)


def quality_results():
    """All quality records of bench/results/quality_quick.json and quality_full.json (for the same
    mesh, density, n and method, the record of the file written last wins), and the runs they
    came from."""
    merged, runs = {}, []
    files = [os.path.join(RESULTS, n) for n in ("quality_quick.json", "quality_full.json")]
    for p in sorted((f for f in files if os.path.exists(f)), key=os.path.getmtime):
        name = os.path.basename(p)
        with open(p) as f:
            d = json.load(f)
        runs.append(dict(file=name, machine=d.get("machine"), commit=d.get("commit"), command=d.get("command"),
                         lloyd_iterations=d.get("lloyd_iterations")))
        for r in d["records"]:
            r["_file"] = name
            merged[(r["mesh"], r["density"], r["n"], r["method"])] = r
    order = {"elk": 0, "bunny00": 1, "armadillo": 2, "fandisk": 3}
    recs = sorted(merged.values(), key=lambda r: (order.get(r["mesh"], 9), r["mesh"], r["density"] != "uniform", r["n"]))
    return recs, runs
