"""The research group's preparation against the FIRE search (``preparation-*`` groups of
the protocol study): the report's section, a function of the run records alone."""

from __future__ import annotations

import numpy as np
from scipy import stats

__all__ = ["QUANTITIES", "preparation_lines"]

#: (label, value of a run record) compared between the two preparations
QUANTITIES = (
    ("phi (packing)", lambda r: r["row"]["phi"]),
    ("Z (packing)", lambda r: r["row"]["z"]),
    ("rattler fraction (packing)", lambda r: r["row"]["n_rattlers"] / r["n"]),
    ("P after", lambda r: r["pressure_after"]),
    ("rattler fraction after", lambda r: r["rattlers_after"]),
    ("kappa2 fit", lambda r: r["row"]["kappa2_fit"]),
    ("kappa2 dipole", lambda r: r["row"]["kappa2_dipole"]),
    ("chi2/dof Eq. 1", lambda r: r["row"]["chi2_dof_elastic"]),
)


def _pairs(recs):
    """{(n, P, protocol, by): (group records, search records)} over the scenes that have
    runs from the group's preparation."""
    out = {}
    for r in recs:
        if r.get("prepare", {}).get("method") == "group":
            out.setdefault((r["n"], r["pressure_target"], r["protocol"], r["by"]), ([], []))[0].append(r)
    for r in recs:
        k = (r["n"], r["pressure_target"], r["protocol"], r["by"])
        if k in out and "prepare" not in r and r["kn_wall_factor"] == 1 and not r["key"].endswith("_bench"):
            out[k][1].append(r)
    return out


def preparation_lines(recs) -> list[str]:
    """The report's section on the preparation (empty without such runs)."""
    groups = {k: v for k, v in _pairs(recs).items() if len(v[0]) >= 2 and len(v[1]) >= 2}
    if not groups:
        return []
    lines = ["## The research group's preparation against the FIRE search", "",
             "The group's way: the packing only ever compressed, each step relaxed by their damped dynamics "
             "(gran/hertz/history, gamma_n 500, fix viscous 0.4, dt 2e-3; `PackParams(prepare=\"compress\", "
             "method=\"group\")`), against the study's FIRE search (the default), on the same seeds' disks, each "
             "inflated by the same protocol. Mean ± seed sd (number of seeds); Welch's t-test between the two.", ""]
    for (n, p, protocol, by), (grp, srch) in sorted(groups.items()):
        lines += [f"N = {n}, P = {p:g}, {protocol}, by {by:g}:", "",
                  "| quantity | group's preparation | FIRE search | Welch t | p |", "|---|---|---|---|---|"]
        for label, get in QUANTITIES:
            a, b = (np.array([get(r) for r in rs], float) for rs in (grp, srch))
            t, pv = stats.ttest_ind(a, b, equal_var=False)
            lines.append(f"| {label} | {a.mean():.4g} ± {a.std(ddof=1):.2g} ({len(a)}) | "
                         f"{b.mean():.4g} ± {b.std(ddof=1):.2g} ({len(b)}) | {t:.2f} | {pv:.3g} |")
        lines.append("")
    return lines
