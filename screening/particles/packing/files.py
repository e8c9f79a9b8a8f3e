"""The files of a packing folder, and reading them back.

A packing folder holds ``run.json`` (parameters, status), while running
``state.npz`` (positions after the last finished stage plus the search history) and,
inside a stage of damped dynamics, ``stage_state.npz`` (that stage's positions,
velocities and atom order after its last block of steps), and when done
``packing.npz``, ``packing.json`` and ``packing.data`` (LAMMPS data file).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from screening import runfolder
from screening.errors import ParameterError
from screening.particles.engine import Resumed
from screening.particles.tally import RunTally

__all__ = ["DATA_FILE", "PACKING_FILE", "RUN_FILE", "STAGE_FILE", "STATE_FILE", "SUMMARY_FILE", "finished_run",
           "load_in_stage", "load_packing"]

RUN_FILE, STATE_FILE, STAGE_FILE, PACKING_FILE, SUMMARY_FILE, DATA_FILE = (
    "run.json", "state.npz", "stage_state.npz", "packing.npz", "packing.json", "packing.data")


def load_in_stage(folder, ident: dict, stage: int, method: str):
    """(x, Resumed, RunTally) saved inside stage ``stage`` of relaxation method ``method``
    (``stage_state.npz``: positions, the dynamics, the cost of the run so far), or None
    where there is no such save (one of an earlier stage, or of another method, is
    stale); a save of a run with other parameters is refused."""
    z = runfolder.load_state(Path(folder) / STAGE_FILE, ident, "packing stage")
    if z is None or int(z["stage"]) != stage or str(z["method"]) != method:
        return None
    return (z["x"], Resumed.from_arrays(z),
            RunTally(int(z["force_evaluations"]), int(z["iterations"]), float(z["wall_time_s"])))


def load_packing(folder) -> dict:
    """Arrays and scalars of ``packing.npz`` as a dict of numpy values."""
    with np.load(Path(folder) / PACKING_FILE) as z:
        return {k: z[k] for k in z.files}


def finished_run(folder, name: str, missing: str = "", unfinished: str = "") -> dict:
    """``run.json`` of the finished packing in ``folder``.

    Raises :class:`ParameterError` on parameter ``name`` if the folder holds no
    finished packing; ``missing`` and ``unfinished`` end the two messages (what to do).
    """
    f = Path(folder)
    if not (f / PACKING_FILE).exists() or not (f / RUN_FILE).exists():
        raise ParameterError(name, f"{folder} holds no finished packing ({PACKING_FILE}){missing}")
    run = json.loads((f / RUN_FILE).read_text())
    if run.get("status") != "done":
        raise ParameterError(name, f"the packing in {folder} is not finished{unfinished}")
    return run
