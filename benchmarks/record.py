"""Where and how every benchmark records what it measured.

One home for: the results folder (``benchmarks/results``, kept in git), the machine and
its load average (other jobs may share the cores, so every record says how loaded the
machine was), writing a result as JSON and markdown side by side, atomically (through
:mod:`screening.provenance`: a killed run never leaves half a file), the markdown table
and machine lines the reports share, and the environment of a child Python that must
import this checkout (``benchmarks`` is not installed with the package).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable, Sequence

from screening import provenance

__all__ = ["ROOT", "RESULTS", "loadavg", "load_span", "machine", "header", "machine_line", "table",
           "write_markdown", "write_result", "replace_block", "child_env", "binomial_band"]

#: the repository root (the folder that holds ``screening/`` and ``benchmarks/``)
ROOT = Path(__file__).resolve().parents[1]
#: where the benchmarks write their results
RESULTS = ROOT / "benchmarks" / "results"


def loadavg() -> list[float] | None:
    """The 1, 5 and 15 minute load averages now (``None`` where the OS has none)."""
    return list(os.getloadavg()) if hasattr(os, "getloadavg") else None


def load_span(before: list[float] | None) -> dict[str, list[float] | None]:
    """``{"loadavg_before": before, "loadavg_after": <now>}`` for a record of one run."""
    return {"loadavg_before": before, "loadavg_after": loadavg()}


def machine() -> dict[str, Any]:
    """Where the benchmark runs: CPU model, cores, load average, Python, platform."""
    return provenance.machine()


def header() -> dict[str, Any]:
    """The first two keys of a result: ``{"machine": ..., "versions": ...}``."""
    return {"machine": machine(), "versions": provenance.versions()}


def machine_line(m: dict[str, Any]) -> str:
    """``"<cpu>, <cores> cores (load <1-minute load>)"`` of a :func:`machine` record."""
    load = m.get("loadavg")
    return f"{m['cpu']}, {m['cores']} cores" + (f" (load {load[0]:.1f})" if load else "")


def table(columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    """A markdown table: the header row, the rule, one line per row of cells (each cell
    already formatted, or formatted by ``str``)."""
    return (["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
            + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows])


def write_markdown(path: str | Path, lines: Sequence[str] | str) -> Path:
    """Write a markdown report atomically: a list of lines ends with a newline, a
    string is written as it is."""
    text = lines if isinstance(lines, str) else "\n".join(lines) + "\n"
    return provenance.write_text(path, text)


def write_result(name: str, data: Any, markdown: Sequence[str] | str | None = None,
                 folder: str | Path | None = None) -> Path:
    """Write ``folder/name.json`` and, if given, ``folder/name.md``; returns the JSON path.

    ``data`` is what the benchmark measured, normally starting with :func:`header`;
    ``markdown`` its report (see :func:`write_markdown`); ``folder`` defaults to
    :data:`RESULTS`.
    """
    folder = RESULTS if folder is None else Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = provenance.write_json(folder / f"{name}.json", data)
    if markdown is not None:
        write_markdown(folder / f"{name}.md", markdown)
    return out


def replace_block(path: str | Path, name: str, text: str) -> Path:
    """Replace the lines between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` of the
    markdown file ``path`` by ``text`` (a generated table in a hand-written page)."""
    path = Path(path)
    s = path.read_text()
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    if begin not in s or end not in s:
        raise ValueError(f"{path}: no block {name!r}")
    head, rest = s.split(begin, 1)
    tail = rest.split(end, 1)[1]
    write_markdown(path, head + begin + "\n" + text.rstrip("\n") + "\n" + end + tail)
    return path


def child_env(**extra: str) -> dict[str, str]:
    """``os.environ`` plus ``extra``, with the repository root first on ``PYTHONPATH``, so
    that a child Python (``-m benchmarks...``, another venv, ``mpiexec``) imports this
    checkout's ``benchmarks`` and ``screening``."""
    path = os.environ.get("PYTHONPATH")
    return dict(os.environ, **extra,
                PYTHONPATH=str(ROOT) + (os.pathsep + path if path else ""))


def binomial_band(n: int, p: float, level: float = 0.99) -> list[int]:
    """[lo, hi]: the central ``level`` interval of a Binomial(n, p) count, the band a
    calibration count (rejections, ±1σ coverage) must lie in."""
    from scipy import stats  # not at import: most benchmarks never need it

    lo, hi = stats.binom.interval(level, n, p)
    return [int(lo), int(hi)]
