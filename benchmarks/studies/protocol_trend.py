"""The size trend of κ² under one protocol (issue 27): does it fall with the container?

The pooled κ² of each size (:func:`benchmarks.studies.protocol_pooled.pooled_groups`,
random effects over seeds) against r_out, three laws fitted by weighted least squares
with the pooled errors taken as known:

* ``constant`` — κ² independent of r_out: κ a material length;
* ``1/r_out^2`` — κ r_out constant: a κ set by the container (a resonance-like length);
* ``power`` — κ² = a (r_out / r_ref)^(−β), β free: the measured slope on log axes.

Each law's χ², degrees of freedom and p (χ² upper tail); β ± its error and the 95 %
interval.  κ r_out per size: √κ² r_out with the delta-method error where κ² > 0, and
the 95 % upper bound √(κ² + 1.96 σ) r_out always (the bound is what a κ² ≤ 0 allows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

from benchmarks.studies.protocol_tables import KAPPA_PAPER

__all__ = ["KAPPA2_PAPER", "Law", "Trend", "bound_lines", "size_trend", "size_trends", "trend_lines"]

KAPPA2_PAPER = KAPPA_PAPER ** 2  # the paper's κ² below its P_c


@dataclass(frozen=True)
class Law:
    """One law fitted to κ²(r_out): its parameters, χ², degrees of freedom and p."""

    name: str
    params: tuple
    errors: tuple
    chi2: float
    dof: int

    @property
    def p(self) -> float:
        """Upper tail of χ² with ``dof`` degrees of freedom (nan without any)."""
        return float(stats.chi2.sf(self.chi2, self.dof)) if self.dof > 0 else math.nan


@dataclass(frozen=True)
class Trend:
    """κ² of one protocol and estimator against r_out (``r_ref``: the smallest r_out,
    where the power law's amplitude ``a`` is κ²)."""

    protocol: str
    estimator: str
    r_out: tuple
    n: tuple
    seeds: tuple
    kappa2: tuple
    err: tuple
    r_ref: float
    laws: tuple

    def kappa_r_out(self) -> list[tuple]:
        """Per size: (κ r_out or None where κ² ≤ 0, its 1σ error or None, the 95 %
        upper bound of κ r_out)."""
        out = []
        for r, k2, e in zip(self.r_out, self.kappa2, self.err):
            hi = math.sqrt(max(0.0, k2 + 1.96 * e)) * r
            if k2 > 0:
                k = math.sqrt(k2)
                out.append((k * r, e / (2 * k) * r, hi))
            else:
                out.append((None, None, hi))
        return out

    def law(self, name: str) -> Law:
        return next(w for w in self.laws if w.name == name)


def _power(x, y, e, r_ref) -> Law:
    """κ² = a (r/r_ref)^(−β) by weighted least squares; the errors from the inverse of
    JᵀWJ at the minimum (infinite where a = 0 leaves β undetermined)."""
    u = np.log(x / r_ref)

    def res(q):
        return (q[0] * np.exp(-q[1] * u) - y) / e

    q = optimize.least_squares(res, (max(y[0], e[0]), 1.0), method="lm").x
    g = np.exp(-q[1] * u)
    jac = np.column_stack([g, -q[0] * u * g]) / e[:, None]
    try:
        err = np.sqrt(np.diag(np.linalg.inv(jac.T @ jac)))
    except np.linalg.LinAlgError:
        err = np.full(2, np.inf)
    return Law("power", tuple(float(v) for v in q), tuple(float(v) for v in err), float(np.sum(res(q) ** 2)),
               len(x) - 2)


def size_trend(protocol: str, estimator: str, r_out, kappa2, err, n=(), seeds=()) -> Trend:
    """Fit the three laws of the module docstring to κ² ± err at the radii ``r_out``
    (at least two sizes; the power law needs three to have a χ² of its own)."""
    order = np.argsort(r_out)
    x, y, e = (np.asarray(v, float)[order] for v in (r_out, kappa2, err))
    if len(x) < 2 or np.any(e <= 0) or len(set(x)) < len(x):
        raise ValueError(f"size_trend: needs >= 2 distinct sizes with positive errors, got r_out {list(x)}")
    r_ref = float(x[0])
    w = 1 / e**2
    c = float(np.sum(w * y) / np.sum(w))
    laws = [Law("constant", (c,), (float(1 / math.sqrt(np.sum(w))),), float(np.sum(w * (y - c) ** 2)), len(x) - 1)]
    g = (r_ref / x) ** 2
    c2 = float(np.sum(w * g * y) / np.sum(w * g * g))
    laws.append(Law("1/r_out^2", (c2,), (float(1 / math.sqrt(np.sum(w * g * g))),),
                    float(np.sum(w * (y - c2 * g) ** 2)), len(x) - 1))
    if len(x) >= 3:
        laws.append(_power(x, y, e, r_ref))
    return Trend(protocol, estimator, tuple(x), tuple(np.asarray(n)[order]) if len(n) else (),
                 tuple(np.asarray(seeds)[order]) if len(seeds) else (), tuple(y), tuple(e), r_ref, tuple(laws))


def _scene(groups, pressure: float, by: float) -> list[dict]:
    return [g for g in groups if g["pressure_target"] == pressure and g["by"] == by and g["kn_wall_factor"] == 1]


def size_trends(groups, pressure: float = 0.4, by: float = 0.25) -> list[Trend]:
    """A :class:`Trend` per (protocol, estimator) with at least two sizes among the
    pooled ``groups`` at ``pressure``, amplitude ``by`` and kn_wall = kn."""
    sel = _scene(groups, pressure, by)
    out = []
    for protocol in sorted({g["protocol"] for g in sel}):
        gs = sorted((g for g in sel if g["protocol"] == protocol), key=lambda g: g["r_out"])
        for est in ("kappa2_fit", "kappa2_dipole"):
            ok = [g for g in gs if g[est] is not None]
            if len({g["r_out"] for g in ok}) == len(ok) >= 2:
                out.append(size_trend(protocol, est, [g["r_out"] for g in ok], [g[est]["value"] for g in ok],
                                      [g[est]["err"] for g in ok], [g["n"] for g in ok],
                                      [len(g["seeds"]) for g in ok]))
    return out


def _law_text(w: Law) -> str:
    if w.name == "power":
        (a, b), (ea, eb) = w.params, w.errors
        lo, hi = b - 1.96 * eb, b + 1.96 * eb
        return f"β = {b:.2f} ± {eb:.2f} (95 % {lo:.2f} to {hi:.2f}), χ² {w.chi2:.2f} / {w.dof} (p {w.p:.2g})"
    return f"{w.params[0]:.3g} ± {w.errors[0]:.2g}, χ² {w.chi2:.2f} / {w.dof} (p {w.p:.2g})"


def trend_lines(groups) -> list[str]:
    """The report's section on the size trend (empty without two sizes of a protocol)."""
    trends = size_trends(groups)
    if not trends:
        return []
    lines = ["## Size trend of kappa2 (P = 0.4, 25 %)", "",
             "The pooled kappa2 of each size (the section above) against r_out, three laws fitted by "
             "weighted least squares with the pooled errors (`benchmarks.studies.protocol_trend`): "
             "constant (kappa a material length), c (r_ref/r_out)^2 (kappa r_out constant) and a power "
             "law a (r_out/r_ref)^-beta; r_ref is the smallest r_out. chi2 / dof and its p per law (a "
             "small p rejects the law). kappa r_out: sqrt(kappa2) r_out ± 1 sigma where kappa2 > 0, and "
             "its 95 % upper bound sqrt(kappa2 + 1.96 sigma) r_out. With three seeds at a size the "
             "random-effects error itself is uncertain; read p as a guide.", "",
             "| protocol | estimator | r_out (N; seeds) | kappa2 | kappa r_out (95 % bound) | constant | "
             "c (r_ref/r_out)^2 | power law |", "|" + "---|" * 8]
    for t in trends:
        sizes = "; ".join(f"{r:.1f} ({n}; {s})" for r, n, s in zip(t.r_out, t.n, t.seeds))
        k2 = "; ".join(f"{v:.2g} ± {e:.1g}" for v, e in zip(t.kappa2, t.err))
        kr = "; ".join(("—" if k is None else f"{k:.2f} ± {ek:.2f}") + f" (< {hi:.2f})"
                       for k, ek, hi in t.kappa_r_out())
        power = _law_text(t.law("power")) if len(t.r_out) >= 3 else "—"
        lines.append(f"| {t.protocol} | {t.estimator.split('_')[1]} | {sizes} | {k2} | {kr} | "
                     f"{_law_text(t.law('constant'))} | {_law_text(t.law('1/r_out^2'))} | {power} |")
    return lines + [""]


def _bound(d) -> str:
    if d is None:
        return "—"
    hi = d["value"] + 1.96 * d["err"]
    return f"{math.sqrt(hi):.3g}" if hi > 0 else "0"


def _paper_at(d) -> str:
    return "—" if d is None else f"{(KAPPA2_PAPER - d['value']) / d['err']:+.1f}"


def bound_lines(groups, pressure: float = 0.4, by: float = 0.25) -> list[str]:
    """The report's table of what each size and protocol allows for κ: the pooled κ²
    (fit, dipole), the 95 % upper bound on κ, and how many errors the paper's κ² lies
    above the pooled value."""
    sel = sorted(_scene(groups, pressure, by), key=lambda g: (g["n"], g["protocol"]))
    if not sel:
        return []
    lines = [f"## What each size and protocol allows for kappa (P = {pressure:g}, {100 * by:g} %)", "",
             "The pooled kappa2 of the section 'Seeds pooled' per size and protocol; kappa bound: the square "
             "root of the 95 % upper bound (value + 1.96 error; 0 where that is negative); paper at: "
             "(0.023^2 - value) / error, how many errors the paper's kappa2 lies above the value (negative: "
             "below it).", "",
             "| N | r_out | protocol | seeds | kappa2 fit | kappa2 dipole | kappa bound (fit) | kappa bound "
             "(dipole) | paper at (fit) | paper at (dipole) |", "|" + "---|" * 10]
    for g in sel:
        f, d = g["kappa2_fit"], g["kappa2_dipole"]
        field = "" if g["fields"] == ["at rest"] else f" ({', '.join(g['fields'])})"
        pm = [("—" if v is None else f"{v['value']:.2g} ± {v['err']:.2g}") for v in (f, d)]
        lines.append(f"| {g['n']} | {g['r_out']:.1f} | {g['protocol']}{field} | {len(g['seeds'])} | {pm[0]} | "
                     f"{pm[1]} | {_bound(f)} | {_bound(d)} | {_paper_at(f)} | {_paper_at(d)} |")
    return lines + [""]
