"""Real packings shared by the particle tests, each made once per session."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from screening.particles import contacts as C
from screening.particles.container import Container
from screening.particles.inflation.files import load_inflation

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


@pytest.fixture(scope="session")
def packing(tmp_path_factory):
    """N = 300 at P = 2: one-step inflations of it relax in a few seconds."""
    out = tmp_path_factory.mktemp("proto") / "p2"
    pack(PackParams(n=300, pressure=2.0, seed=4), out, progress=None)
    return out


def check_balanced(folder, kn_wall=KN):
    """The inflation in ``folder`` ends below the force tolerance (numpy); its arrays."""
    z = load_inflation(folder)
    box = Container(float(z["r_out"]), float(z["r_c_after"]), KN, kn_wall)
    # a distributed source changes every radius (radius_after)
    c = C.contacts(z["x_after"], z.get("radius_after", z["radius"]), box)
    assert np.hypot(*c.force.T).max() < 1e-6
    return z
