"""Build and locate the package's LAMMPS plugin (native Hertz pair and annulus fix).

The PyPI ``lammps`` wheel ships the LAMMPS headers and ``liblammps.so``, so a plugin
compiled against them loads into the running LAMMPS with ``plugin load`` — no LAMMPS
rebuild.  ``screening/particles/lammps/screening_hertz.cpp`` defines

* ``pair_style screening/hertz KN CUTOFF``: frictionless Hertz disks on per-atom radii,
  without the shear-history bookkeeping of ``gran/hertz/history`` (measured ~2x
  cheaper per force evaluation, ``benchmarks/results/particles.md``);
* ``fix screening/annulus R_OUT R_C KN KN_WALL``: the Hertz wall and central disk,
  in C++ instead of a Python ``fix external`` callback (which cost ~30 % of an
  evaluation at N = 45 000).

It is compiled once, on first use, with the system C++ compiler (``$CXX``, else
``c++``/``g++``) into a cache folder (``$SCREENING_CACHE``, else
``$XDG_CACHE_HOME/screening``, else ``~/.cache/screening``), named by a hash of the
source, the LAMMPS library and the compiler, and written atomically.  Without a
compiler :func:`plugin_path` returns ``None`` and says why; the relaxation methods
that need the plugin then fall back to the slower styles with the same force law
(see :mod:`screening.particles.engine`).
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

from screening.particles.lammps.runtime import mpich_file

SOURCE = Path(__file__).with_name("screening_hertz.cpp")


def cache_dir() -> Path:
    """Folder of the compiled plugin (created on demand)."""
    if os.environ.get("SCREENING_CACHE"):
        return Path(os.environ["SCREENING_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "screening"


def _lammps_dir() -> Path:
    from importlib.util import find_spec

    spec = find_spec("lammps")
    if spec is None or spec.origin is None:
        raise FileNotFoundError("the lammps Python module is not installed")
    return Path(spec.origin).parent


def _compiler() -> str | None:
    for c in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        if c and shutil.which(c):
            return shutil.which(c)
    return None


_why_not: str | None = None


def unavailable_reason() -> str | None:
    """Why the plugin could not be built in this process (``None`` if it was, or was
    not tried yet)."""
    return _why_not


@functools.lru_cache(maxsize=None)
def plugin_path() -> str | None:
    """Path of the compiled plugin, building it if needed; ``None`` if impossible.

    The reason of a failure is kept in :func:`unavailable_reason`.
    """
    global _why_not
    try:
        lam = _lammps_dir()
    except FileNotFoundError as exc:
        _why_not = str(exc)
        return None
    lib = lam / "liblammps.so.0"
    if not lib.exists():
        lib = lam / "liblammps.so"
    inc = lam / "include" / "lammps"
    mpi_h = mpich_file("mpi.h", "include")
    mpi_inc = None if mpi_h is None else mpi_h.parent
    cxx = _compiler()
    if cxx is None:
        _why_not = "no C++ compiler found (set CXX or install g++)"
        return None
    if not (inc / "pair.h").exists() or not lib.exists() or mpi_inc is None:
        _why_not = f"LAMMPS headers ({inc}), library ({lib}) or mpi.h (mpich wheel) not found"
        return None
    try:
        cxx_version = subprocess.run([cxx, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        _why_not = f"{cxx} --version failed: {exc}"
        return None
    st = lib.stat()
    key = hashlib.sha256(b"\0".join([SOURCE.read_bytes(), str(lib.resolve()).encode(),
                                     str(st.st_size).encode(), str(int(st.st_mtime)).encode(),
                                     cxx_version.encode()])).hexdigest()[:16]
    out = cache_dir() / f"screening_hertz-{key}.so"
    if out.exists():
        return str(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    cmd = [cxx, "-O3", "-std=c++17", "-fPIC", "-shared", "-DLAMMPS_SMALLBIG",
           '-DSCREENING_LAMMPS_VERSION="wheel"', f"-I{inc}", f"-I{mpi_inc}", str(SOURCE),
           "-o", str(tmp), str(lib), f"-Wl,-rpath,{lib.parent}"]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.SubprocessError) as exc:
        _why_not = f"compiling the plugin failed: {exc}"
        return None
    if r.returncode != 0:
        tmp.unlink(missing_ok=True)
        _why_not = "compiling the plugin failed:\n" + (r.stderr or r.stdout)[-2000:]
        return None
    os.replace(tmp, out)
    return str(out)
