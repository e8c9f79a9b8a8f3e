"""The engine a task ran on, and the rule that one sweep runs on one engine.

The same method can run on two engines: with the native plugin (``screening/hertz``,
native wall) or, where a worker cannot compile it, on ``gran/hertz/history`` with a
Python boundary callback (:func:`screening.particles.engine.resolve_method`).  Both
give the same forces but not the same packings (other round-off, other trajectories),
so a sweep whose tasks ran on different engines mixes two preparations.  Each task's
row records its engine; the sweep records the first in ``sweep.json`` (``engine``) and
refuses a task on another unless mixing is allowed (then ``mixed_engines`` lists them).
"""

from __future__ import annotations

import json
from pathlib import Path

from screening.errors import ParameterError
from screening.provenance import write_json

__all__ = ["task_engine", "check_engine"]


def task_engine(pack_summary: dict, inflation_summary: dict) -> dict:
    """The engine of one task: the packing's method, pair style and boundary, and the
    inflation's pair style and boundary (``{"method", "pair", "boundary",
    "inflation"}``)."""
    e = pack_summary.get("engine") or {}
    return {"method": pack_summary.get("method"), "pair": e.get("pair"), "boundary": e.get("boundary"),
            "inflation": inflation_summary.get("engine")}


def check_engine(root, task: str, row: dict, allow_mixed: bool = False) -> None:
    """Accept the engine of the finished task named ``task`` (its row ``row``) into the
    sweep in folder ``root``: the first task's engine becomes the sweep's.

    Raises
    ------
    ParameterError
        ``allow_mixed_engines``: the task ran on another engine than the sweep's and
        mixing is not allowed; the task's ``result.json`` is moved aside
        (``result.rejected.json``), so the task counts as not done.
    """
    engine = row.get("engine")
    if engine is None:  # a row of a sweep made before engines were recorded
        return
    meta_path = Path(root) / "sweep.json"
    meta = json.loads(meta_path.read_text())
    have = meta.get("engine")
    if have is None:
        write_json(meta_path, {**meta, "engine": engine})
        return
    if have == engine:
        return
    if not allow_mixed:
        done = Path(root) / "tasks" / task / "result.json"
        if done.exists():
            done.replace(done.with_name("result.rejected.json"))
        raise ParameterError("allow_mixed_engines",
                             f"task {task} ran on engine {engine}, the sweep in {root} on {have} "
                             "(sweep.json); a worker without a C++ compiler falls back to "
                             "gran/hertz/history, which makes other packings: give that worker a "
                             "compiler (CXX), or allow mixed engines")
    mixed = meta.get("mixed_engines") or [have]
    if engine not in mixed:
        write_json(meta_path, {**meta, "mixed_engines": [*mixed, engine]})
