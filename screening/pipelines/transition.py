r"""The transition pressure :math:`P_c` from κ against :math:`\ln(1/P)`.

The paper's picture: above :math:`P_c` the response is quasi-elastic (κ = 0); below it
dipole screening sets in with a κ roughly independent of P.  The estimator is a
change-point (step) fit in :math:`x = \ln(1/P)`:

.. math:: \kappa(x) = \begin{cases} 0 & x < x_c \\ \kappa_a & x > x_c \end{cases}

by least squares over the split between consecutive distinct pressures
(:math:`\kappa_a` the mean κ of the anomalous side); :math:`x_c` is the midpoint (in
ln P) between the two pressures at the split.  A sample counts with κ = 0 unless its
verdict is ``"screened"`` (so ``"elastic"``, ``"elastic_compliant"`` and
``"localised"`` are all "not screened").  The confidence interval comes from a
bootstrap over samples — at each pressure, samples are resampled with replacement —
as the 16th–84th percentiles of :math:`P_c` (a 68 % interval), so that the error bar
reflects the sample-to-sample scatter the paper reports.  With one sample per pressure
the interval reflects only the grid: it is the pair of pressures bracketing the step.
"""

from __future__ import annotations

import math

import numpy as np

from screening.errors import ParameterError

__all__ = ["step_fit", "transition", "screened_kappa"]


def screened_kappa(rows):
    """κ per row for the step fit: the estimate when the verdict is screened, else 0."""
    return np.array([float(r["kappa"]) if r.get("model") == "screened" and r.get("kappa")
                     is not None else 0.0 for r in rows])


def step_fit(x, y):
    """Least-squares step 0 → κ_a in x (sorted or not).

    Returns
    -------
    x_c, kappa_a, sse : float
        Split point (midpoint between the bracketing distinct x), the mean of y beyond
        it, and the residual sum of squares.  With all y zero, x_c is +inf.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    levels = np.unique(x)
    if len(levels) < 2:
        raise ParameterError("pressures", "need at least two distinct pressures for a step fit")
    best = None
    # From "all elastic" down, so that ties (e.g. all y = 0) keep the larger elastic side.
    for i in range(len(levels), -1, -1):
        # split below levels[i]: x < levels[i] elastic side (i = len: all elastic)
        if i == len(levels):
            low = np.ones(len(x), bool)
            x_c = math.inf
        else:
            low = x < levels[i]
            x_c = -math.inf if i == 0 else 0.5 * (levels[i - 1] + levels[i])
        ka = float(np.mean(y[~low])) if np.any(~low) else 0.0
        sse = float(np.sum(y[low] ** 2) + np.sum((y[~low] - ka) ** 2))
        if best is None or sse < best[2] - 1e-15 * max(1.0, best[2]):
            best = (x_c, ka, sse)
    return best


def transition(rows, bootstrap=1000, seed=0):
    r"""P_c with a bootstrap interval and κ of the anomalous phase.

    Parameters
    ----------
    rows : list of dict
        Sweep table rows with ``pressure_target`` (or ``pressure``), ``model``, ``kappa``.
    bootstrap : int
        Resamples of the samples at each pressure.
    seed : int

    Returns
    -------
    dict
        ``p_c``, ``p_c_low``, ``p_c_high`` (68 % interval; None when no step lies
        within the sampled pressures), ``kappa_anomalous`` and
        ``kappa_anomalous_err`` (standard error of the mean κ of the screened samples
        below P_c; both None when no sample below P_c is screened), ``n_rows``,
        ``pressures``, ``method``.
    """
    rows = [r for r in rows if r.get("pressure_target", r.get("pressure")) is not None]
    if len(rows) < 2:
        raise ParameterError("DIR", f"need finished tasks at >= 2 pressures, found {len(rows)} rows")
    p = np.array([float(r.get("pressure_target", r.get("pressure"))) for r in rows])
    if np.any(~np.isfinite(p)) or np.any(p <= 0):
        raise ParameterError("pressure", "all pressures must be finite and > 0")
    x = np.log(1 / p)
    y = screened_kappa(rows)
    x_c, ka, _ = step_fit(x, y)
    groups = [np.nonzero(x == lv)[0] for lv in np.unique(x)]
    boot = _bootstrap_splits(x, y, groups, bootstrap, seed)
    finite = boot[np.isfinite(boot)]
    lo_x, hi_x = _interval(x, x_c, groups, finite)
    anomalous = y[(x > x_c) & (y > 0)]
    bounds = sorted(v for v in (_to_p(lo_x), _to_p(hi_x)) if v is not None)
    return {
        "p_c": _to_p(x_c),
        "p_c_low": bounds[0] if bounds and _to_p(x_c) is not None else None,
        "p_c_high": bounds[-1] if bounds and _to_p(x_c) is not None else None,
        "bootstrap_fraction_with_step": float(len(finite) / len(boot)) if len(boot) else None,
        # No screened sample below P_c: there is no anomalous κ to report, not κ = 0.
        "kappa_anomalous": float(np.mean(anomalous)) if len(anomalous) else None,
        "kappa_anomalous_err": float(np.std(anomalous, ddof=1) / math.sqrt(len(anomalous)))
        if len(anomalous) > 1 else None,
        "n_rows": len(rows),
        "pressures": sorted(set(p.tolist()), reverse=True),
        "method": "least-squares step in ln(1/P), bootstrap over samples (16-84 %)",
    }


def _to_p(xc):
    """P of a split in x = ln(1/P); None outside the sampled range (no step seen)."""
    return float(math.exp(-xc)) if math.isfinite(xc) else None


def _bootstrap_splits(x, y, groups, bootstrap, seed):
    """The step's x_c of ``bootstrap`` resamples, each resampling the samples of every
    pressure (``groups``: the row indices at each distinct x) with replacement."""
    rng = np.random.default_rng(seed)
    boot = []
    for _ in range(int(bootstrap)):
        idx = np.concatenate([rng.choice(g, size=len(g), replace=True) for g in groups])
        boot.append(step_fit(x[idx], y[idx])[0])
    return np.array(boot)


def _interval(x, x_c, groups, finite):
    """The 68 % interval of x_c: the 16th-84th percentiles of the bootstrap splits with a
    step (``finite``), or with one sample per pressure the grid cell around the step."""
    lo_x, hi_x = (np.percentile(finite, [16, 84]) if len(finite) else (x_c, x_c))
    levels = np.unique(x)
    if all(len(g) == 1 for g in groups) and math.isfinite(x_c):
        i = np.searchsorted(levels, x_c)
        lo_x, hi_x = levels[max(i - 1, 0)], levels[min(i, len(levels) - 1)]
    return lo_x, hi_x
