"""A real packing shared by the particle tests (N = 600 at P = 30, made once)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams

KN = 2e5
PACKED = PackParams(n=600, pressure=30.0, seed=3)


@pytest.fixture(scope="session")
def packed(tmp_path_factory):
    """(folder, result) of :data:`PACKED`; tests that write into a packing copy it first
    (:func:`copy_packing`)."""
    out = tmp_path_factory.mktemp("pack") / "p30"
    res = pack(PACKED, out, progress=None)
    return out, res


def copy_packing(src: Path, dst: Path) -> Path:
    """A fresh folder holding the finished packing of ``src`` (no inflation)."""
    dst.mkdir(parents=True)
    for name in ("run.json", "packing.npz", "packing.json"):
        shutil.copy(src / name, dst / name)
    return dst
