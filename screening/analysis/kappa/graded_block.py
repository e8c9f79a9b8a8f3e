r"""The graded-elastic and two-zone models tested against Eq. 1: :func:`graded_block`.

Each model of :class:`~screening.analysis.kappa.graded.GradedFitter` is fitted to the
data and to the same sector-bootstrap replicates as the verdict, and its χ² gain over
Eq. 1 is tested in the null world (:data:`RULE`); the outcome is a
:class:`GradedBlock` of :class:`GradedTest` rows, ``KappaResult.graded``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from screening.analysis.kappa.blocks import Block, optional, plain
from screening.analysis.kappa.bootstrap import error_scale, signed_err
from screening.analysis.kappa.graded import nu_of
from screening.analysis.kappa.models import _chi2_rows
from screening.analysis.kappa.selection import bootstrap_p, null_world
from screening.blas import one_blas_thread

__all__ = ["RULE", "GradedTest", "GradedBlock", "graded_block", "chi2_fixed_shapes"]


def chi2_fixed_shapes(M, Y, E, d0=None):
    """χ² of profiles Y ± E (B, bins) against each fixed unit shape (rows of M, (G, bins)),
    amplitude ``d0`` or free: (B, G)."""
    Y, W = np.asarray(Y, float), 1.0 / np.asarray(E, float) ** 2
    a, b = (W * Y) @ M.T, W @ (M * M).T
    yWy = np.sum(W * Y * Y, axis=1)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        c = yWy - a**2 / b if d0 is None else yWy - 2 * d0 * a + d0**2 * b
    return np.where(np.isfinite(c), c, np.inf)


RULE = ("per model m: T = chi2_elastic - chi2_m against Eq. 1, p from the same sector "
        "bootstrap in the null world as the verdict (replicate deviations added to the "
        "Eq. 1 fit, m refitted on the grid), p = (1 + #{T* >= T}) / (1 + B); "
        "preferred over Eq. 1 if p < alpha; errors: spread of the replicates' "
        "parameters times error_scale(S) = sqrt(S/(S-1)) sqrt(nu/(nu-2)), nu = S - 1")


@dataclass(frozen=True, kw_only=True)
class GradedTest(Block):
    """One graded or two-zone model against Eq. 1.

    Attributes
    ----------
    alpha : float or None
        Exponent of ``graded_power`` [1].
    r_p, ratio : float or None
        Core radius [length] and core-over-outer moduli [1] of ``two_zone``.
    amplitude : float
        d(r_in) of the fit [length].
    chi2, dof, chi2_dof, n_params
        Goodness of the fit.
    statistic, p_value : float
        χ²(Eq. 1) − χ²(model) and its null-world bootstrap p.
    preferred : bool
        p < alpha.
    at_search_edge : bool
    alpha_err, r_p_err : float or None
        Bootstrap errors [1], [length].
    ratio_err_factor : float or None
        The ratio's error as a factor (it lives on a log scale).
    """

    alpha: float | None = optional()
    r_p: float | None = optional()
    ratio: float | None = optional()
    amplitude: float
    chi2: float
    dof: int
    chi2_dof: float
    n_params: int
    statistic: float
    p_value: float
    preferred: bool
    at_search_edge: bool
    alpha_err: float | None = optional()
    r_p_err: float | None = optional()
    ratio_err_factor: float | None = optional()


@dataclass(frozen=True)
class GradedBlock(Block):
    """The graded and two-zone tests of one profile (``KappaResult.graded``).

    Attributes
    ----------
    lam_over_mu, nu : float
        λ/μ of the graded media and ν = λ/(λ + 2μ).
    rule : str
    alpha : float
        Significance level.
    fits : dict
        Model name -> :class:`GradedTest`, in the order fitted.
    pressure_profile : dict or None
        The (``r``, ``pressure``) table the ``graded_pressure`` model used.
    note : str or None
        Why ``graded_pressure`` was not fitted, where it was asked for.
    range : list or None
        Fitted range [length].
    """

    lam_over_mu: float
    nu: float
    rule: str
    alpha: float
    fits: dict
    pressure_profile: dict | None = None
    note: str | None = optional()
    range: list | None = None

    def to_dict(self) -> dict:
        """The JSON layout: the models' rows at the top level, between ``alpha`` and
        ``pressure_profile``."""
        out = super().to_dict()
        rest = {k: out.pop(k) for k in list(out)[list(out).index("fits"):]}
        return {**out, **plain(rest.pop("fits")), **rest}


def graded_block(gfitter, y, err, eq1, Y, E, d0, sectors, alpha, scale=None, block=1):
    r"""Fits of the graded and two-zone models and their test against Eq. 1.

    Parameters
    ----------
    gfitter : GradedFitter
    y, err : (bins,) arrays
        The data profile [length].
    eq1 : (bins,) array
        Bin means of the unit-amplitude Eq. 1 on the same bins.
    Y, E : (B, bins) arrays
        Sector-bootstrap replicate profiles and their errors [length].
    d0 : float or None
        Imposed amplitude, or None (free).
    sectors : int
    alpha : float
        Significance level.
    scale : float, optional
        Factor on the replicates' spread (default
        :func:`~screening.analysis.kappa.bootstrap.error_scale` of ``sectors``).
    block : int
        Sectors per block of the replicates' draws (:mod:`~screening.analysis.kappa.angular`).

    Returns
    -------
    GradedBlock
        Without ``pressure_profile`` and ``range`` (the caller knows them).
    """
    y, err = np.asarray(y, float), np.asarray(err, float)
    # (B, bins) x (bins, grid) products: a multithreaded BLAS sharing the cores with
    # another job was measured 10x slower on them than one thread
    with one_blas_thread():
        fits = gfitter.fit(y, err, d0)
        c_e, a_e = _chi2_rows(eq1[None, :], y, 1.0 / err**2, d0)
        mu0 = float(a_e[0]) * eq1
        boot = gfitter.fit_many(Y, E, d0)
        Z = null_world(Y, y[None, :], mu0[None, :], sectors, block)
        null_e = chi2_fixed_shapes(eq1[None, :], Z, E, d0)[:, 0]
        null = gfitter.fit_many(Z, E, d0)
    scale = error_scale(sectors, block=block) if scale is None else scale
    tests = {}
    for m, f in fits.items():
        t = float(c_e[0]) - f.chi2
        p = bootstrap_p(t, (null_e - null[m][0])[np.isfinite(null[m][0])])
        errs = {}
        for name, reps in boot[m][1].items():
            v = np.log(reps) if name == "ratio" else reps
            e = scale * signed_err(v)
            # the ratio lives on a log scale: its error is a factor
            errs["ratio_err_factor" if name == "ratio" else f"{name}_err"] = \
                math.exp(e) if name == "ratio" else e
        tests[m] = GradedTest(**f.params, amplitude=f.amplitude, chi2=f.chi2, dof=f.dof,
                              chi2_dof=f.chi2_dof, n_params=f.n_params, statistic=t,
                              p_value=p, preferred=bool(np.isfinite(p) and p < alpha),
                              at_search_edge=f.at_search_edge, **errs)
    return GradedBlock(lam_over_mu=gfitter.lam_over_mu, nu=nu_of(gfitter.lam_over_mu),
                       rule=RULE, alpha=alpha, fits=tests)
