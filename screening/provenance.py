"""Provenance and atomic file writes shared by every result-writing module.

Every result file records its parameters and the versions of `screening`, LAMMPS and
scikit-fem (:func:`versions`).  Files are written to a temporary name in the same
folder and renamed, so a killed run never leaves a half-written file.
"""

from __future__ import annotations

import json
import os
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["versions", "to_json", "write_json", "write_text", "write_bytes", "write_npz", "machine"]


def _dist_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def versions() -> dict[str, str | None]:
    """Versions of the packages that determine a result (``None`` if not installed)."""
    from screening import __version__

    return {
        "screening": __version__,
        "lammps": _dist_version("lammps"),
        "scikit-fem": _dist_version("scikit-fem"),
        "numpy": _dist_version("numpy"),
        "scipy": _dist_version("scipy"),
    }


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def to_json(obj: Any, **kw) -> str:
    """JSON text of ``obj``; numpy types become Python types, non-finite floats ``null``."""
    return json.dumps(_jsonable(obj), allow_nan=False, **kw)


def _atomic(path: Path, write) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp creates 0600; give the file the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    text = to_json(obj, indent=2) + "\n"
    return _atomic(Path(path), lambda fh: fh.write(text.encode()))


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    return _atomic(Path(path), lambda fh: fh.write(text.encode()))


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return _atomic(Path(path), lambda fh: fh.write(data))


def write_npz(path: str | Path, **arrays) -> Path:
    """Write a compressed ``.npz`` atomically (``np.savez_compressed``)."""
    return _atomic(Path(path), lambda fh: np.savez_compressed(fh, **arrays))


def machine() -> dict[str, Any]:
    """Where a benchmark ran: CPU model, core count, load average, Python version."""
    import platform

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "loadavg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }
