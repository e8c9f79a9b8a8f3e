"""Build and locate the package's LAMMPS plugin (native Hertz pair and annulus fix).

The PyPI ``lammps`` wheel ships the LAMMPS headers and ``liblammps.so``, so a plugin
compiled against them loads into the running LAMMPS with ``plugin load`` — no LAMMPS
rebuild.  ``screening/particles/lammps/screening_hertz.cpp`` defines

* ``pair_style screening/hertz KN CUTOFF``: frictionless Hertz disks on per-atom radii,
  without the shear-history bookkeeping of ``gran/hertz/history`` (measured ~2x
  cheaper per force evaluation, ``benchmarks/results/particles.md``), on several
  OpenMP threads when the run asks for them (``omp_threads``; compiled with
  ``-fopenmp`` where the compiler accepts it, else serial);
* ``fix screening/annulus R_OUT R_C KN KN_WALL``: the Hertz wall and central disk,
  in C++ instead of a Python ``fix external`` callback (which cost ~30 % of an
  evaluation at N = 45 000);

and ``screening_pfire.cpp`` the command ``screening/pfire``: one FIRE minimisation over
the positions and the log radius scale to balance at a target pressure
(:mod:`screening.particles.packing.pressure`).

It is compiled once, on first use, with the system C++ compiler (``$CXX``, else
``c++``/``g++``) into a cache folder (``$SCREENING_CACHE``, else
``$XDG_CACHE_HOME/screening``, else ``~/.cache/screening``), named by a hash of the
source, the LAMMPS library and the compiler, and written atomically.  Without a
compiler :func:`plugin` holds no path but the reason; the relaxation methods
that need the plugin then fall back to the slower styles with the same force law
(see :mod:`screening.particles.engine`).
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from screening.particles.lammps.runtime import mpich_file

__all__ = ["SOURCE", "SOURCES", "Plugin", "cache_dir", "plugin"]

SOURCE = Path(__file__).with_name("screening_hertz.cpp")
# compiled into one library: the pair, the boundary fix screening/annulus, the
# pressure-controlled FIRE command screening/pfire and its Jacobi preconditioner
SOURCES = tuple(Path(__file__).with_name(f) for f in ("screening_hertz.cpp", "screening_annulus.cpp",
                                                      "screening_pfire.cpp", "screening_jacobi.cpp"))


@dataclass(frozen=True)
class Plugin:
    """The outcome of building the plugin: its library path, or why there is none.

    Attributes
    ----------
    path : str or None
        The compiled shared library (``plugin load`` it into LAMMPS).
    reason : str or None
        Why it could not be built (``None`` when ``path`` is set).
    """

    path: str | None
    reason: str | None = None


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


def _toolchain() -> tuple[str, Path, Path, Path] | str:
    """(compiler, LAMMPS library, LAMMPS include folder, mpi.h folder), or why not."""
    try:
        lam = _lammps_dir()
    except FileNotFoundError as exc:
        return str(exc)
    lib = lam / "liblammps.so.0"
    if not lib.exists():
        lib = lam / "liblammps.so"
    inc = lam / "include" / "lammps"
    mpi_h = mpich_file("mpi.h", "include")
    mpi_inc = None if mpi_h is None else mpi_h.parent
    cxx = _compiler()
    if cxx is None:
        return "no C++ compiler found (set CXX or install g++)"
    if not (inc / "pair.h").exists() or not lib.exists() or mpi_inc is None:
        return f"LAMMPS headers ({inc}), library ({lib}) or mpi.h (mpich wheel) not found"
    return cxx, lib, inc, mpi_inc


@functools.cache
def plugin() -> Plugin:
    """The compiled plugin, built on first use in this process (then cached).

    Returns
    -------
    Plugin
        Its path, or ``path=None`` and the reason it could not be built.
    """
    tools = _toolchain()
    if isinstance(tools, str):
        return Plugin(None, tools)
    cxx, lib, inc, mpi_inc = tools
    try:
        cxx_version = subprocess.run([cxx, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        return Plugin(None, f"{cxx} --version failed: {exc}")
    # the wheel's liblammps carries its own OpenMP runtime: link the plugin to that one
    # (--as-needed then drops the compiler's), so one process holds one thread pool
    gomp = sorted((lib.parent.parent / "lammps.libs").glob("libgomp*.so*"))
    omp = ["-fopenmp", *(["-Wl,--as-needed", str(gomp[0]), f"-Wl,-rpath,{gomp[0].parent}"] if gomp else [])]
    st = lib.stat()
    key = hashlib.sha256(b"\0".join([*(src.read_bytes() for src in SOURCES), str(lib.resolve()).encode(),
                                     str(st.st_size).encode(), str(int(st.st_mtime)).encode(),
                                     cxx_version.encode(), " ".join(omp).encode()])).hexdigest()[:16]
    out = cache_dir() / f"screening_hertz-{key}.so"
    if out.exists():
        return Plugin(str(out))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    cmd = [cxx, "-O3", "-std=c++17", "-fPIC", "-shared", "-DLAMMPS_SMALLBIG",
           '-DSCREENING_LAMMPS_VERSION="wheel"', f"-I{inc}", f"-I{mpi_inc}", *map(str, SOURCES),
           "-o", str(tmp), str(lib), f"-Wl,-rpath,{lib.parent}"]
    try:
        # threads in the pair where the compiler has OpenMP (used only when asked for)
        r = subprocess.run([*cmd, *omp], capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.SubprocessError) as exc:
        return Plugin(None, f"compiling the plugin failed: {exc}")
    if r.returncode != 0:
        tmp.unlink(missing_ok=True)
        return Plugin(None, "compiling the plugin failed:\n" + (r.stderr or r.stdout)[-2000:])
    os.replace(tmp, out)
    return Plugin(str(out))
