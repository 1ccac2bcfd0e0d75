"""The native code in the built zip (capacity_scatter/lib/) is self-contained: every shipped
binary needs only glibc, libstdc++, libgcc_s and the libraries shipped beside it (RUNPATH
$ORIGIN), each with its licence; it loads and scatters in a root holding nothing else (the
system's TBB and GMP out of reach), with the same samples as the build's library with the
system's TBB and GMP; the README states the glibc floor that scripts/glibc_floor.sh reads.
Needs root or unprivileged user namespaces (for chroot)."""

import glob
import os
import re
import shutil
import subprocess
import zipfile

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
BUILD = os.environ.get("CAPSCATTER_BUILD", os.path.join(ROOT, "build"))


def _system_libs():
    with open(os.path.join(ROOT, "addon", "system_libs.txt")) as f:
        return {l.strip() for l in f if l.strip() and not l.startswith("#")}


@pytest.fixture(scope="module")
def lib_dir(tmp_path_factory):
    found = sorted(glob.glob(os.path.join(BUILD, "dist", "capacity_scatter-*.zip")))
    assert found, "no %s/dist/capacity_scatter-*.zip: build the project first" % BUILD
    out = tmp_path_factory.mktemp("zip")
    with zipfile.ZipFile(found[-1]) as z:
        z.extractall(out)
    return out / "capacity_scatter" / "lib"


def dynamic(path):
    """(NEEDED sonames, RUNPATH) of an ELF file, from readelf -d."""
    text = subprocess.run(["readelf", "-d", str(path)], capture_output=True, text=True,
                          check=True).stdout
    needed = re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", text)
    runpath = re.findall(r"\(RUNPATH\)\s+Library runpath: \[([^\]]+)\]", text)
    return needed, runpath[0] if runpath else None


def shipped(lib_dir):
    return sorted(p for p in lib_dir.iterdir() if p.is_file() and ".so" in p.name)


def test_needed_libraries_are_allowed(lib_dir):
    files = shipped(lib_dir)
    names = {p.name for p in files}
    assert "libcapscatter.so" in names
    allowed = _system_libs() | names
    for p in files:
        needed, _ = dynamic(p)
        assert set(needed) <= allowed, (p.name, sorted(set(needed) - allowed))
    needed, runpath = dynamic(lib_dir / "libcapscatter.so")
    assert runpath == "$ORIGIN"
    # What it needs beyond the system is shipped, not merely allowed by name.
    assert {n for n in needed if n not in _system_libs()} <= names


def test_shipped_libraries_carry_their_licences(lib_dir):
    licences = lib_dir / "licenses"
    for p in shipped(lib_dir):
        if p.name == "libcapscatter.so":
            continue
        owner = subprocess.run(["dpkg", "-S", os.path.realpath("/lib/x86_64-linux-gnu/" + p.name)],
                               capture_output=True, text=True)
        assert owner.returncode == 0, owner.stderr
        pkg = owner.stdout.split(":")[0]
        assert (licences / (pkg + ".copyright")).is_file(), (p.name, pkg)
    for copyright in licences.glob("*.copyright"):
        for text in set(re.findall(r"/usr/share/common-licenses/([A-Za-z0-9.+_-]*[A-Za-z0-9+_-])",
                                   copyright.read_text())):
            if os.path.exists("/usr/share/common-licenses/" + text):
                assert (licences / text).is_file(), (copyright.name, text)


def _smoke_program(tmp_path):
    exe = tmp_path / "abi_smoke"
    subprocess.run(["gcc", "-std=c11", "-O1", "-I", os.path.join(ROOT, "native", "include"),
                    "-o", str(exe), os.path.join(HERE, "abi_smoke.c")], check=True)
    return exe


def _system_closure(lib):
    """{soname: path} of the system libraries the loader picks for lib (glibc, libstdc++...)."""
    out = subprocess.run(["ldd", str(lib)], capture_output=True, text=True, check=True).stdout
    libs = {}
    for line in out.splitlines():
        words = line.split()
        if len(words) >= 3 and words[1] == "=>" and words[0] in _system_libs():
            libs[words[0]] = words[2]
        elif words and words[0].startswith("/") and "ld-linux" in words[0]:
            libs[os.path.basename(words[0])] = words[0]
    return libs


def _chroot_command(root, argv):
    if os.geteuid() == 0:
        return ["chroot", str(root)] + argv
    return ["unshare", "--user", "--map-root-user", "chroot", str(root)] + argv


def test_loads_and_scatters_with_only_glibc_and_libstdcxx(lib_dir, tmp_path):
    exe = _smoke_program(tmp_path)
    root = tmp_path / "root"
    libdir = root / "lib" / "x86_64-linux-gnu"
    libdir.mkdir(parents=True)
    (root / "lib64").mkdir()
    for soname, path in _system_closure(exe).items() | _system_closure(
            lib_dir / "libcapscatter.so").items():
        shutil.copy(path, libdir / soname)
        if soname.startswith("ld-linux"):
            shutil.copy(path, root / "lib64" / soname)
    shutil.copytree(lib_dir, root / "addon" / "lib")
    shutil.copy(exe, root / "abi_smoke")
    present = sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())
    assert not [p for p in present if re.search(r"tbb|gmp", p) and not p.startswith("addon/")]

    proc = subprocess.run(_chroot_command(root, ["/abi_smoke", "/addon/lib/libcapscatter.so"]),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, (proc.stderr, present)
    lines = proc.stdout.splitlines()
    assert lines[0] == "abi 1" and len(lines) == 41, proc.stdout

    # The same samples as the build's library, which loads the system's TBB and GMP.
    ref = subprocess.run([str(exe), os.path.join(BUILD, "lib", "libcapscatter.so")],
                         capture_output=True, text=True, timeout=300)
    assert ref.returncode == 0, ref.stderr
    assert proc.stdout == ref.stdout


def test_readme_states_the_glibc_floor():
    """The README gives the floor of the zip built on Debian 12 (the reference build); a build on
    another release is held to the floor the script reads, which must be found."""
    out = subprocess.run([os.path.join(ROOT, "scripts", "glibc_floor.sh")], capture_output=True,
                         text=True, check=True).stdout
    glibc = re.search(r"^glibc (2\.\d+)$", out, re.M)
    cxx = re.search(r"^libstdc\+\+ (GLIBCXX_3\.4\.\d+)$", out, re.M)
    assert glibc and cxx, out
    with open("/etc/debian_version") as f:
        release = f.read().split(".")[0]
    with open(os.path.join(ROOT, "README.md")) as f:
        readme = f.read()
    assert "built on Debian 12" in readme
    if release == "12":
        assert "glibc %s or newer" % glibc.group(1) in readme, out
        assert "(%s)" % cxx.group(1) in readme, out
