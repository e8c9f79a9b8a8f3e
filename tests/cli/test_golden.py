"""Byte identity of the result files of ``pack``, ``inflate`` and ``kappa --json``.

``tests/data/golden/`` was written by the code before the package was reorganised
(``python -m tests.cli.test_golden`` regenerates it, deliberately).  A fixed seed on the
same machine and library versions gives the same bits, so any change of behaviour in
the move shows up here: every JSON key and value (less wall times, load averages and
the folder names) and a SHA-256 of every array of the ``.npz`` files.

Floating point in LAMMPS and NumPy may differ on another CPU or with other library
versions; the test then skips, naming what differs, rather than compare bits that were
never meant to agree.
"""

import hashlib
import json
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).parents[1] / "data" / "golden"
VOLATILE = {"wall_time_s", "loadavg", "dir", "source", "analysis_s"}
PACK = ["pack", "--n", "2000", "--pressure", "0.4", "--seed", "7", "--out", "pk", "--quiet", "--json"]
INFLATE = ["inflate", "pk", "--quiet", "--json"]
KAPPA = ["kappa", "pk", "--json", "--seed", "3"]


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k not in VOLATILE}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def _npz_digest(path: Path) -> dict:
    with np.load(path) as z:
        return {k: hashlib.sha256(np.ascontiguousarray(z[k]).tobytes()).hexdigest() + f" {z[k].dtype}"
                for k in sorted(z.files)}


def platform_key() -> dict:
    """What the bits depend on: CPU, and the versions of the numerical libraries."""
    from importlib.metadata import version

    cpu = ""
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                   if line.startswith("model name"))
    except (OSError, StopIteration):
        cpu = platform.processor()
    return {"cpu": cpu, "machine": platform.machine(),
            **{name: version(name) for name in ("lammps", "numpy", "scipy", "scikit-fem")}}


def produce(folder: Path) -> dict:
    """Run the three commands in ``folder``; every result, normalised."""
    out = {}
    for name, argv in (("pack", PACK), ("inflate", INFLATE), ("kappa", KAPPA)):
        proc = subprocess.run([sys.executable, "-m", "screening", *argv], cwd=folder, capture_output=True,
                              text=True, check=True)
        out[f"{name}.stdout"] = _strip(json.loads(proc.stdout))
    for name in ("packing.json", "inflation.json", "run.json"):
        out[name] = _strip(json.loads((folder / "pk" / name).read_text()))
    for name in ("packing.npz", "inflation.npz"):
        out[name] = _npz_digest(folder / "pk" / name)
    return out


@pytest.fixture(scope="module")
def golden():
    ref = json.loads((GOLDEN / "results.json").read_text())
    here = platform_key()
    if ref["platform"] != here:
        pytest.skip(f"golden files were written on {ref['platform']}, this is {here}")
    return ref


def test_pack_inflate_kappa_byte_identical(golden, tmp_path):
    fresh = produce(tmp_path)
    for name, expected in golden["results"].items():
        assert fresh[name] == expected, f"{name} differs from tests/data/golden"


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        record = {"platform": platform_key(), "results": produce(Path(tmp))}
    GOLDEN.mkdir(parents=True, exist_ok=True)
    (GOLDEN / "results.json").write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN / 'results.json'}")
