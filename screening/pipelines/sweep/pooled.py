r"""The samples at one pressure pooled: :func:`per_pressure`, :func:`pool_rows`.

A sweep keeps each task's row (``result.json``), not its particles, so the samples at a
pressure are pooled from their per-sample estimates: the random-effects pool of
:func:`screening.analysis.kappa.pooling.pool_values` (Cochran's Q for whether the samples
agree, the between-sample variance τ² in the error), for κ² of the fit and of the dipole
estimator.  Where the particles are at hand, ``estimate_kappa(Samples(...))`` pools
them fully (:mod:`screening.analysis.kappa.pooled`); its κ² error has the same
between-sample term.

This replaces the inverse-variance means the reports used (which assume the samples
agree: τ² = 0); ``PooledValue.mean_fixed`` and ``err_within`` are those old numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from screening.analysis.kappa.pooling import PooledValue, pool_values

__all__ = ["PressurePool", "pool_rows", "per_pressure", "POOLED_KEYS"]

POOLED_KEYS = ("kappa2_fit", "kappa2_dipole")


@dataclass(frozen=True)
class PressurePool:
    """The samples of one pressure pooled.

    Attributes
    ----------
    pressure_target : float
    samples : int
        Rows at that pressure.
    kappa2_fit, kappa2_dipole : PooledValue or None
        The pool of each estimate over the rows that have it (None: fewer than one).
    """

    pressure_target: float
    samples: int
    kappa2_fit: PooledValue | None
    kappa2_dipole: PooledValue | None

    def to_dict(self) -> dict:
        return {"pressure_target": self.pressure_target, "samples": self.samples,
                **{k: None if getattr(self, k) is None else getattr(self, k).to_dict()
                   for k in POOLED_KEYS}}


def _usable(row, key):
    v, e = row.get(key), row.get(f"{key}_err")
    return v is not None and e is not None and math.isfinite(v) and math.isfinite(e) and e > 0


def pool_rows(rows, key="kappa2_fit") -> PooledValue | None:
    """:func:`pool_values` of ``row[key] ± row[key + "_err"]`` over the rows that have
    both (finite, error > 0); None where none has."""
    use = [r for r in rows if _usable(r, key)]
    if not use:
        return None
    return pool_values([r[key] for r in use], [r[f"{key}_err"] for r in use])


def per_pressure(rows) -> tuple:
    """:class:`PressurePool` per distinct ``pressure_target`` of the sweep's rows,
    highest pressure first."""
    out = []
    for p in sorted({r["pressure_target"] for r in rows}, reverse=True):
        sel = [r for r in rows if r["pressure_target"] == p]
        out.append(PressurePool(p, len(sel), *(pool_rows(sel, k) for k in POOLED_KEYS)))
    return tuple(out)
