"""The gmsh mesh cache: reuse, and where it lives (the environment, never the checkout)."""

from pathlib import Path

import numpy as np

import screening
from screening.fem import mesh
from screening.fem.mesh.cache import cache_dir, cache_path


def test_gmsh_cache_reused(tmp_path, monkeypatch):
    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path))
    a = mesh.annulus(2.0, 9.0, 0.7, generator="gmsh")
    files = list(tmp_path.glob("annulus-*.msh"))
    assert len(files) == 1
    stamp = files[0].stat().st_mtime_ns
    b = mesh.annulus(2.0, 9.0, 0.7, generator="gmsh")
    assert files[0].stat().st_mtime_ns == stamp  # read, not rewritten
    assert np.array_equal(a.t, b.t) and np.allclose(a.doflocs, b.doflocs)
    mesh.annulus(2.0, 9.0, 0.6, generator="gmsh")  # other parameters, other file
    assert len(list(tmp_path.glob("annulus-*.msh"))) == 2


def test_cache_dir_from_the_environment_when_used(tmp_path, monkeypatch):
    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path / "a"))
    assert cache_dir() == tmp_path / "a"
    # read on use, not at import: a later change is seen
    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path / "b"))
    assert cache_dir() == tmp_path / "b"
    assert cache_path({"kind": "hole", "h": 1.0}).parent == tmp_path / "b"
    assert cache_path({"kind": "hole", "h": 1.0}).name.startswith("hole-")
    assert cache_path({"kind": "hole", "h": 1.0}) != cache_path({"kind": "hole", "h": 2.0})


def test_cache_dir_defaults_to_the_user_cache(tmp_path, monkeypatch):
    monkeypatch.delenv("SCREENING_MESH_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "screening" / "meshes"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == tmp_path / "home" / ".cache" / "screening" / "meshes"
    checkout = Path(screening.__file__).resolve().parents[1]
    assert checkout not in cache_dir().parents


def test_uncached_generation_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("SCREENING_MESH_CACHE", str(tmp_path / "never"))
    m = mesh.annulus(2.0, 9.0, 1.0, generator="gmsh", cache=False)
    assert m.t.shape[1] > 0 and not (tmp_path / "never").exists()
