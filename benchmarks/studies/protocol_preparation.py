"""The research group's preparation, its faster path and the FIRE search
(``preparation-*`` groups of the protocol study): the report's section, a function of
the run records (and the packings' costs) alone."""

from __future__ import annotations

import numpy as np
from scipy import stats

from screening.pipelines.sweep import pool_rows

__all__ = ["POOLED", "PREPARATIONS", "QUANTITIES", "kind", "preparation_lines"]

#: (label, value of a run record) compared between the preparations
QUANTITIES = (
    ("phi (packing)", lambda r: r["row"]["phi"]),
    ("Z (packing)", lambda r: r["row"]["z"]),
    ("rattler fraction (packing)", lambda r: r["row"]["n_rattlers"] / r["n"]),
    ("P after", lambda r: r["pressure_after"]),
    ("rattler fraction after", lambda r: r["rattlers_after"]),
    ("kappa2 fit", lambda r: r["row"]["kappa2_fit"]),
    ("kappa2 dipole", lambda r: r["row"]["kappa2_dipole"]),
    ("chi2/dof Eq. 1", lambda r: r["row"]["chi2_dof_elastic"]),
    ("two-zone r_p", lambda r: r["row"].get("r_p_two_zone")),
)
#: (label, row key) pooled over the seeds of each preparation (random effects)
POOLED = (("kappa2 fit pooled", "kappa2_fit"), ("kappa2 dipole pooled", "kappa2_dipole"))
#: the preparations in column order: (kind, column label, suffix of the packing folder)
PREPARATIONS = (("group", "group's preparation", "_group"), ("group-fast", "faster path", "_group-fast"),
                ("search", "FIRE search", ""))


def kind(rec) -> str:
    """Which preparation made the packing of a run record: ``group`` (the group's
    damped compression), ``group-fast`` (the same with the tight stages by FIRE) or
    ``search`` (the study's default)."""
    prep = rec.get("prepare")
    if prep is None:
        return "search"
    return "group-fast" if prep.get("tight_method") else "group"


def _scenes(recs):
    """{(n, P, protocol, by): {kind: records}} over the scenes with runs from a group
    preparation."""
    out = {}
    for r in recs:
        if kind(r) != "search":
            out.setdefault((r["n"], r["pressure_target"], r["protocol"], r["by"]), {})
    for r in recs:
        k = (r["n"], r["pressure_target"], r["protocol"], r["by"])
        if k in out and r["kn_wall_factor"] == 1 and not r["key"].endswith("_bench"):
            out[k].setdefault(kind(r), []).append(r)
    for by_kind in out.values():
        # the search's packings of the same seeds only: a paired ensemble, not the study's all
        seeds = {r["seed"] for k, rs in by_kind.items() if k != "search" for r in rs}
        if "search" in by_kind:
            by_kind["search"] = [r for r in by_kind["search"] if r["seed"] in seeds]
    return out


def _welch(a, b) -> str:
    if len(a) < 2 or len(b) < 2:
        return "–"
    return f"{stats.ttest_ind(a, b, equal_var=False)[1]:.3g}"


def _cell(a) -> str:
    return f"{a.mean():.4g} ± {a.std(ddof=1):.2g} ({len(a)})" if len(a) >= 2 else "–"


def _pooled_cell(recs, key) -> str:
    pv = pool_rows([r["row"] for r in recs], key) if len(recs) >= 2 else None
    return "–" if pv is None else f"{pv.value:.3g} ± {pv.err:.2g} (Q p {pv.p_heterogeneity:.2g})"


def _cost_rows(n, p, seeds_of, kinds, packings) -> list[str]:
    """Evaluations and wall time of the packings (``packings``: ``packings.json``)."""
    rows = []
    for label, key in (("packing force evaluations", "force_evaluations"), ("packing wall s", "wall_time_s"),
                       ("load (1 min) while packing", "loadavg")):
        cells = []
        for k in kinds:
            suffix = dict((kk, s) for kk, _, s in PREPARATIONS)[k]
            v = [packings.get(f"pack_n{n}_p{p:g}_s{s}{suffix}", {}).get(key) for s in seeds_of[k]]
            v = [x[0] if key == "loadavg" else x for x in v if x is not None]
            cells.append(f"{min(v):.3g}–{max(v):.3g} ({len(v)})" if v else "–")
        rows.append(f"| {label} | " + " | ".join(cells) + " | | | |")
    return rows


def preparation_lines(recs, packings=None) -> list[str]:
    """The report's section on the preparation (empty without such runs)."""
    scenes = {k: v for k, v in _scenes(recs).items() if sum(len(x) >= 2 for x in v.values()) >= 2}
    if not scenes:
        return []
    lines = ["## The research group's preparation, its faster path and the FIRE search", "",
             "The group's way: the packing only ever compressed, each step relaxed by their damped dynamics "
             "(gran/hertz/history, gamma_n 500, fix viscous 0.4, dt 2e-3; `PackParams(prepare=\"compress\", "
             "method=\"group\")`). The faster path: the same compression with the search stages by the same "
             "dynamics on the native pair and the tight stages (to max|F| < 1e-6) handed over to FIRE "
             "(`method=\"group-native\"` at dt 3e-3, `tight_method=\"fire\"`). The FIRE search is the study's "
             "default. Same seeds' disks (the search's column: the seeds the other columns have), each packing "
             "inflated by the same protocol. Mean ± seed sd (number of seeds); Welch's t-test p between each "
             "two of them; pooled: the random-effects pool of the per-run bootstrap values with Cochran's Q p "
             "(`screening.pipelines.sweep.pool_rows`). Costs: range over seeds (wall times on a shared, "
             "loaded machine).", ""]
    for (n, p, protocol, by), by_kind in sorted(scenes.items()):
        kinds = [k for k, _, _ in PREPARATIONS]
        labels = [lab for _, lab, _ in PREPARATIONS]
        lines += [f"N = {n}, P = {p:g}, {protocol}, by {by:g}:", "",
                  "| quantity | " + " | ".join(labels) + " | p fast–group | p group–search | p fast–search |",
                  "|---|---|---|---|---|---|---|"]
        for label, get in QUANTITIES:
            v = {k: np.array([x for r in by_kind.get(k, []) if (x := get(r)) is not None], float) for k in kinds}
            lines.append(f"| {label} | " + " | ".join(_cell(v[k]) for k in kinds) +
                         f" | {_welch(v['group-fast'], v['group'])} | {_welch(v['group'], v['search'])} | "
                         f"{_welch(v['group-fast'], v['search'])} |")
        for label, key in POOLED:
            lines.append(f"| {label} | " + " | ".join(_pooled_cell(by_kind.get(k, []), key) for k in kinds)
                         + " | | | |")
        if packings:
            seeds_of = {k: sorted(r["seed"] for r in by_kind.get(k, [])) for k in kinds}
            lines += _cost_rows(n, p, seeds_of, kinds, packings)
        lines.append("")
    return lines
