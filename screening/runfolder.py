"""Run folders: identity, resume and atomic state, shared by pack, inflate and sweep.

A long run (a packing, an inflation, a sweep) writes into a folder that says what it
holds and how far it got, so that a killed run resumes and a run with other
parameters is refused instead of mixed in:

* a small JSON file (``run.json`` of a packing, ``sweep.json`` of a sweep) with the
  run's *identity* — the parameters that define the result, never the ones that only
  change how fast it is computed (threads) — and its status;
* an ``.npz`` state written atomically after each finished stage, which carries the
  identity too (:func:`save_state`, :func:`load_state`).

Every write goes through :mod:`screening.provenance` (temporary file + rename), so a
killed process leaves the previous state or the new one, never half a file.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from screening.errors import ParameterError
from screening.provenance import to_json, write_npz

__all__ = ["jsonable", "differing", "status", "save_state", "load_state"]


def jsonable(obj) -> dict:
    """``obj`` (a dict of parameters) as it reads back from JSON (tuples become lists,
    numpy scalars plain numbers), so that saved and current identities compare equal."""
    return json.loads(to_json(obj))


def differing(saved: dict, mine: dict) -> list[str]:
    """Sorted names of the parameters on which two identities differ."""
    return sorted(k for k in set(saved) | set(mine) if saved.get(k) != mine.get(k))


def status(out: Path, kind: str, identity: dict, done_files: tuple[str, ...], state_file: str,
           force: bool = False, run_file: str = "run.json") -> str:
    """How to continue the run of ``kind`` with ``identity`` in folder ``out``.

    Returns ``"new"`` (nothing to resume, or ``force``), ``"resume"`` (a state of this
    run exists) or ``"done"`` (its status is done and every file of ``done_files``
    exists).  Raises :class:`ParameterError` (parameter ``out``) for a path that is
    not a folder, a non-empty folder of something else, or a run of another kind or
    with other parameters.
    """
    out = Path(out)
    if not out.exists():
        return "new"
    if not out.is_dir():
        raise ParameterError("out", f"{out} exists and is not a folder")
    run = out / run_file
    if not run.exists():
        if any(not f.name.startswith(".") for f in out.iterdir()):
            raise ParameterError("out", f"{out} is not empty and holds no {run_file}: not a screening "
                                 f"{kind} folder; choose another folder")
        return "new"
    saved = json.loads(run.read_text())
    if saved.get("kind") != kind:
        raise ParameterError("out", f"{out} holds a '{saved.get('kind')}' run, not a {kind} run")
    mine = jsonable(identity)
    if saved.get("parameters") != mine:
        diff = differing(saved.get("parameters", {}), mine)
        raise ParameterError("out", f"{out} holds a different run (differs in {', '.join(diff)}); "
                             "choose another folder")
    if force:
        return "new"
    if saved.get("status") == "done" and all((out / f).exists() for f in done_files):
        return "done"
    return "resume" if (out / state_file).exists() else "new"


def save_state(path: Path, identity: dict, **arrays) -> None:
    """Write a resumable state (atomically), tagged with the run's identity."""
    write_npz(path, identity=np.array(to_json(identity)), **arrays)


def load_state(path: Path, identity: dict, what: str = "run") -> dict | None:
    """The state saved by :func:`save_state`, or ``None`` if there is none.

    Raises :class:`ParameterError` (parameter ``DIR``) if it belongs to a run with
    other parameters (``what`` names the run in the message).
    """
    path = Path(path)
    if not path.exists():
        return None
    with np.load(path) as z:
        saved = json.loads(str(z["identity"]))
        if saved != jsonable(identity):
            raise ParameterError("DIR", f"{path.parent} holds an unfinished {what} with different parameters "
                                 f"(differs in {', '.join(differing(saved, jsonable(identity)))}); "
                                 "pass --force to restart it")
        return {k: z[k] for k in z.files if k != "identity"}
