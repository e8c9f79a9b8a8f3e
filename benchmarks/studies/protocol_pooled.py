"""The protocol study's samples pooled: one statement per group of seeds.

The run files keep each inflation's row and binned profile, not its particles (the
inflation folders live outside git), so the groups are pooled from what those allow:

* κ² of the fit and of the dipole estimator, each with its per-run sector-bootstrap
  error: the random-effects pool (:func:`screening.pipelines.sweep.pool_rows`), Cochran's
  Q for whether the seeds agree, z = pooled / error;
* the calibrated per-run p-values of the models against Eq. 1 (the rule's p, the
  two-zone and graded power-law tests: null-world sector bootstraps, uniform under Eq. 1)
  combined by Fisher's method, −2 Σ ln p against χ²_{2n}: is there a deviation from Eq. 1
  in the group, by that model, at all;
* the graded power-law α pooled like κ²;
* the profile itself: each run's residual from its own Eq. 1 fit (amplitude free,
  nominal bin errors), averaged over 20 ≤ r ≤ 0.87 r_out (r = 20–150 at r_out = 172)
  in units of d0; its seed mean against the seeds' own scatter (Student t, n − 1 dof):
  a common deviation must stand out of the sample-to-sample scatter.

:func:`pooled_groups` returns the records, :func:`pooled_lines` the report's section.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from screening.analysis.kappa.models import Bins
from screening.continuum.theory import radial_displacement
from screening.pipelines.sweep import pool_rows

__all__ = ["groups_of", "pooled_groups", "pooled_lines", "residual", "edges_of", "fisher"]

WINDOW = (20.0, 0.87)  # r from 20 to 0.87 r_out (150 at the paper's r_out = 172)


def edges_of(r):
    """Bin edges of a profile of equal-width bins from its mean radii ``r`` [length]: in
    a bin of width w about c (particles uniform in area) the mean radius is
    c + w²/(12 c)."""
    r = np.asarray(r, float)
    w = (r[-1] - r[0]) / (len(r) - 1)
    c = r - w * w / (12 * r)
    w = (c[-1] - c[0]) / (len(c) - 1)
    return np.concatenate([c - w / 2, [c[-1] + w / 2]])


def residual(rec) -> float:
    """Mean residual of the run's binned profile from its own Eq. 1 fit (amplitude free,
    weighted by the nominal bin errors; the model averaged over each bin's area, as the
    estimator does) over the window, in units of d0."""
    pr = rec["profile"]
    r, y, e = (np.asarray(pr[k], float) for k in ("r", "d_r", "d_r_err"))
    f = Bins(edges_of(r)).of(lambda x: radial_displacement(
        np.clip(x, rec["r_in"], rec["r_out"]), rec["r_in"], rec["r_out"], 1.0, 0.0))
    w = 1 / e**2
    a = np.sum(w * f * y) / np.sum(w * f * f)
    sel = (r >= WINDOW[0]) & (r <= WINDOW[1] * rec["r_out"])
    return float(np.mean((y - a * f)[sel]) / rec["d0"])


def fisher(ps) -> float | None:
    """Fisher's combination of independent p-values (None without any)."""
    ps = [p for p in ps if p is not None and math.isfinite(p) and p > 0]
    if not ps:
        return None
    return float(stats.chi2.sf(-2 * np.sum(np.log(ps)), 2 * len(ps)))


def _inflight_records(flight):
    """Each unfinished damped run's FIRE rest (else its last snapshot), shaped like a run
    record (``field`` says which)."""
    out = []
    for key, entries in flight.items():
        e = entries[-1]
        name = "rest" if "rest" in e else "snapshot" if "snapshot" in e else None
        if name is None:
            continue
        f = e[name]
        n, p, s, protocol, kw, by = key.split("_")
        out.append({"key": key, "n": int(n[1:]), "pressure_target": float(p[1:]), "seed": int(s[1:]),
                    "protocol": protocol, "kn_wall_factor": float(kw[2:]), "by": float(by[2:]),
                    "row": f["row"], "profile": f["profile"], "r_in": f["r_in"], "r_out": f["r_out"],
                    "d0": f["d0"], "field": "then FIRE" if name == "rest" else "snapshot"})
    return out


def groups_of(recs, flight) -> dict:
    """(N, P, protocol, kn_wall, by) -> the run records of its seeds, for the groups with
    at least two (finished runs, and the unfinished damped ones from ``flight``)."""
    done = {r["key"] for r in recs}
    # the distributed source (by None) has no central-disk model to pool: its own section
    allr = [r for r in recs if not r["key"].endswith("_bench") and r["by"] is not None]
    allr += [r for r in _inflight_records(flight) if r["key"] not in done]
    out = {}
    for r in allr:
        out.setdefault((r["n"], r["pressure_target"], r["protocol"], r["kn_wall_factor"], r["by"]),
                       []).append(r)
    return {k: sorted(v, key=lambda r: r["seed"]) for k, v in sorted(out.items()) if len(v) > 1}


def _t_test(values):
    v = np.asarray(values, float)
    m, sem = float(v.mean()), float(v.std(ddof=1) / math.sqrt(len(v)))
    return m, sem, float(2 * stats.t.sf(abs(m) / sem, len(v) - 1)) if sem > 0 else math.nan


def _group(key, runs) -> dict:
    rows = [r["row"] for r in runs]
    out = {"n": key[0], "pressure_target": key[1], "protocol": key[2], "kn_wall_factor": key[3],
           "by": key[4], "r_out": runs[0]["r_out"], "seeds": [r["seed"] for r in runs],
           "fields": sorted({r.get("field", "at rest") for r in runs})}
    for name in ("kappa2_fit", "kappa2_dipole", "alpha_graded"):
        pv = pool_rows(rows, name)
        out[name] = None if pv is None or len(pv.values) < len(rows) else pv.to_dict()
    out["fisher"] = {m: fisher([r.get(col) for r in rows]) if all(col in r for r in rows) else None
                     for m, col in (("rule", "fit_score"), ("two_zone", "p_two_zone"),
                                    ("graded_power", "p_graded_power"))}
    res = [residual(r) for r in runs]
    m, sem, p = _t_test(res)
    out["residual"] = {"per_seed": res, "mean": m, "sem": sem, "p": p,
                       "window": [WINDOW[0], WINDOW[1] * runs[0]["r_out"]]}
    return out


def pooled_groups(recs, flight) -> list[dict]:
    """The pooled record of every group of seeds (see the module docstring)."""
    return [_group(k, v) for k, v in groups_of(recs, flight).items()]


def _pv(d, spec=".2g"):
    if d is None:
        return "—"
    z = d["value"] / d["err"]
    return (f"{d['value']:.3g} ± {d['err']:{spec}} (z {z:+.1f}; Q p {d['p_heterogeneity']:.2g})")


def _p(v):
    return "—" if v is None else f"{v:.2g}"


def pooled_lines(groups) -> list[str]:
    """The report's section: every group of seeds pooled (``groups``: :func:`pooled_groups`)."""
    if not groups:
        return []
    lines = ["## Seeds pooled (issue 26)", "",
             "Every group of seeds of one scene and protocol, pooled from what the run files keep (rows "
             "and binned profiles; the particles are not committed, so `screening kappa --pool` cannot be "
             "rerun on them here): kappa2 fit and dipole, random-effects pool of the per-run "
             "sector-bootstrap values (`screening.pipelines.sweep.pool_rows`; z = pooled / error, Q p < "
             "0.01: the seeds disagree beyond their errors); Fisher's combination of the per-run "
             "calibrated p-values against Eq. 1 (rule: the verdict's test; two-zone; graded power law); "
             "the graded power-law alpha pooled; Eq. 1 residual: each run's profile minus its own Eq. 1 "
             "fit, averaged over r = 20 to 0.87 r_out, in units of d0, seed mean ± its scatter-based "
             "error and the Student-t p (n - 1 dof). Damped runs that did not come to rest enter with "
             "their FIRE rest (`then FIRE`).", "",
             "| N | P | protocol | kn_wall/kn | by | seeds | kappa2 fit pooled | kappa2 dipole pooled | "
             "Fisher p: rule | two-zone | graded power | alpha pooled | Eq. 1 residual [d0] (t p) |",
             "|" + "---|" * 13]
    for g in groups:
        f, rs = g["fisher"], g["residual"]
        field = "" if g["fields"] == ["at rest"] else f" ({', '.join(g['fields'])})"
        lines.append(f"| {g['n']} | {g['pressure_target']:g} | {g['protocol']}{field} | "
                     f"{g['kn_wall_factor']:g} | {g['by']:g} | {len(g['seeds'])} | {_pv(g['kappa2_fit'])} | "
                     f"{_pv(g['kappa2_dipole'])} | {_p(f['rule'])} | {_p(f['two_zone'])} | "
                     f"{_p(f['graded_power'])} | {_pv(g['alpha_graded'])} | "
                     f"{rs['mean']:+.2g} ± {rs['sem']:.1g} ({_p(rs['p'])}) |")
    return lines + [""]
