"""Every benchmark is a module of the ``benchmarks`` package: it imports without running
(no ``sys.path`` edits, nothing measured at import), and the ones with a usage answer it."""

import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import benchmarks
from benchmarks import record

MODULES = sorted(m.name for m in pkgutil.walk_packages(benchmarks.__path__, "benchmarks."))
# NGSolve's worker runs in a separate Python that has NGSolve (not a dependency)
NEEDS = {"benchmarks.perf.ngsolve_worker": "ngsolve"}


def test_the_layout():
    names = set(MODULES)
    for folder in ("perf", "calibration", "studies", "tools"):
        assert f"benchmarks.{folder}" in names
    assert {"benchmarks.studies.protocols", "benchmarks.studies.sweep_report",
            "benchmarks.calibration.calibrate_polar", "benchmarks.tools.ship_large_runs",
            "benchmarks.perf.bench_particles", "benchmarks.record"} <= names


@pytest.mark.parametrize("name", MODULES)
def test_imports_without_side_effects(name):
    if name in NEEDS:
        pytest.importorskip(NEEDS[name])
    mod = importlib.import_module(name)
    assert isinstance(mod.__all__, list)
    assert mod.__doc__


def test_no_sys_path_edits():
    root = Path(benchmarks.__file__).parent
    for path in root.rglob("*.py"):
        assert "sys.path" not in path.read_text(), path


def test_help_from_the_repository_root():
    for args in (["benchmarks.studies.protocols", "--help"], ["benchmarks.calibration.calibrate_polar",
                                                              "--help"]):
        out = subprocess.run([sys.executable, "-m", *args], cwd=record.ROOT, env=record.child_env(),
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        assert "usage" in out.stdout.lower() or "python -m benchmarks" in out.stdout
