"""The cache of gmsh meshes: straight-sided gmsh 2.2 ``.msh`` files named by a hash
of their parameters, reloaded through :func:`screening.fem.mesh.load` so that the
cache exercises the same path as a user's file.

The folder is ``$SCREENING_MESH_CACHE`` when set, else the user's cache directory
(``$XDG_CACHE_HOME``, default ``~/.cache``, then ``screening/meshes``), read when a
mesh is looked up (:func:`cache_dir`): never the source checkout.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from screening.fem.mesh.files import from_meshio, load
from screening.fem.mesh.gmsh_mesh import generate

__all__ = ["cache_dir", "cache_path", "gmsh_cached"]


def cache_dir() -> Path:
    """Folder of cached gmsh meshes: ``$SCREENING_MESH_CACHE``, else
    ``$XDG_CACHE_HOME/screening/meshes`` (``~/.cache/screening/meshes``); read from
    the environment on every call, created only when a mesh is written."""
    if "SCREENING_MESH_CACHE" in os.environ:
        return Path(os.environ["SCREENING_MESH_CACHE"])
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "screening" / "meshes"


def cache_path(params):
    """Path of the cached mesh of the generator parameters ``params`` (a dict of
    :func:`screening.fem.mesh.gmsh_mesh.generate`'s arguments)."""
    text = json.dumps(params, sort_keys=True)
    digest = hashlib.sha1(text.encode()).hexdigest()[:16]
    return cache_dir() / f"{params['kind']}-{digest}.msh"


def gmsh_cached(params, cache):
    """Straight-sided gmsh mesh of ``params``: read from the cache when ``cache``
    and present, else generated (and, with ``cache``, written atomically)."""
    path = cache_path(params)
    if cache and path.exists():
        return load(path, _straight=True)
    mesh_io = generate(**params)
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.msh")
        mesh_io.write(tmp, file_format="gmsh22", binary=True)
        os.replace(tmp, path)
    return from_meshio(mesh_io, _straight=True)
