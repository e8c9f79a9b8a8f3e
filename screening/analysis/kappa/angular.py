r"""Correlation between neighbouring sectors, and the block length of the sector bootstrap.

The rule resamples the S angular sectors of the annulus.  Drawn one at a time
(i.i.d.), the bootstrap treats them as independent; real non-affine noise is not: its
displacement is correlated over a few disk spacings, so neighbouring sectors share
noise (measured on the shipped N = 45 000 runs: lag-1 correlation of the per-sector κ²
+0.45 at 16 sectors, +0.86 at 64, where independent sectors give −1/(S − 1)).  The
variance of a mean over sectors is then :math:`(\gamma_0 + 2\sum_h \gamma_h)/S`, and an
i.i.d. bootstrap only sees :math:`\gamma_0/S`: its errors are too small and its p too
small with them.

**Circular block bootstrap** (:func:`block_draws`).  A replicate draws S/L blocks of L
adjacent sectors, each starting at any of the S sectors and wrapping past 2π.  Its
variance of a mean over sectors is exactly :math:`S^{-1}\sum_{|h|<L}(1 - |h|/L)
\hat\gamma_h` (circular sample autocovariances): the Bartlett-kernel (Newey–West)
variance with bandwidth L.  For independent sectors its expectation is
:math:`\sigma^2 (S - L)/S^2`, so the bias factor that is :math:`S/(S-1)` for single
sectors becomes :math:`S/(S - L) = b/(b - 1)` with :math:`b = S/L` blocks, and the
variance carries about b − 1 degrees of freedom: every small-cluster factor of the rule
(:func:`~screening.analysis.kappa.bootstrap.error_scale`,
:func:`~screening.analysis.kappa.selection.null_world`) uses b where it used S.

**The block length from the data** (:func:`choose_block`).  Each sector's influence on
an estimate is read off the i.i.d. replicates themselves: the replicate values
regressed on how often each sector was drawn (:func:`sector_influence`; the dipole's κ²
serves, being vectorised and cheap).  Its circular lag-1 correlation
(:func:`lag_correlation`) gives the bandwidth by Andrews' rule for the Bartlett kernel
with an AR(1) model, :math:`M = 1.1447\,(\alpha S)^{1/3}`,
:math:`\alpha = 4\rho^2/((1-\rho)^2(1+\rho)^2)`, ρ clipped at 0; L is the largest
divisor of S not above M that leaves at least :data:`MIN_BLOCKS` blocks.  At the
null (white noise) ρ is near −1/(S − 1) and L = 1: the i.i.d. bootstrap is unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from screening.analysis.kappa.blocks import Block
from screening.errors import ParameterError

__all__ = ["MIN_BLOCKS", "SectorBlock", "block_draws", "sector_influence", "lag_correlation",
           "andrews_bandwidth", "choose_block", "check_block"]

#: fewest blocks the automatic choice leaves (b − 1 degrees of freedom of the variance)
MIN_BLOCKS = 8


@dataclass(frozen=True)
class SectorBlock(Block):
    """How the sectors were resampled.

    Attributes
    ----------
    block : int
        L, adjacent sectors per block of the circular block bootstrap (1: i.i.d. sectors).
    blocks : int
        b = S / L, the independent clusters the small-cluster factors count.
    lag1_correlation : float
        Circular lag-1 correlation of the sectors' influence on the dipole κ² (measured
        also when the block was given).
    bandwidth : float
        Andrews' Bartlett bandwidth from it [sectors].
    rule : str
        "auto" (from the data) or "given".
    """

    block: int
    blocks: int
    lag1_correlation: float = math.nan
    bandwidth: float = math.nan
    rule: str = "given"


def check_block(block, sectors, fewest=4):
    """``block`` as an int: a divisor of ``sectors`` leaving at least ``fewest`` blocks."""
    if isinstance(block, bool) or int(block) != block or block < 1 or sectors % int(block) \
            or sectors // int(block) < fewest:
        raise ParameterError("sector_block", f"must be 'auto' or a divisor of sectors = {sectors} "
                                             f"leaving at least {fewest} blocks, got {block!r}")
    return int(block)


def block_draws(sectors, block, replicates, seed):
    """(replicates, sectors) int array: how often each sector is drawn when S/L circular
    blocks of L = ``block`` adjacent sectors are drawn per replicate.  ``block`` 1 gives
    the same array as :func:`~screening.analysis.kappa.bootstrap.sector_draws` (same seed)."""
    S, L = int(sectors), check_block(block, int(sectors), 1)
    rng = np.random.default_rng(seed)
    starts = rng.integers(0, S, size=(replicates, S // L))
    out = np.zeros((replicates, S), int)
    cols = (starts[:, :, None] + np.arange(L)[None, None, :]) % S
    np.add.at(out, (np.arange(replicates)[:, None, None], cols), 1)
    return out


def sector_influence(draws, values):
    """(S,) each sector's linear influence on ``values`` (one per replicate of ``draws``):
    the least-squares slope of the values on the draw counts, centred (the counts sum to
    S, so only differences between sectors are defined)."""
    w = np.asarray(draws, float)
    v = np.asarray(values, float)
    ok = np.isfinite(v)
    X, y = w[ok] - w[ok].mean(0), v[ok] - v[ok].mean()
    c = np.linalg.lstsq(X, y, rcond=None)[0]
    return c - c.mean()


def lag_correlation(series, lag=1):
    """Circular lag-``lag`` autocorrelation of ``series`` (NaN for a constant one)."""
    c = np.asarray(series, float) - np.mean(series)
    den = float(np.sum(c * c))
    return float(np.sum(c * np.roll(c, -lag)) / den) if den > 0 else math.nan


def andrews_bandwidth(rho, n):
    """Andrews' (1991) bandwidth of the Bartlett kernel for an AR(1) series of ``n``
    values with lag-1 correlation ``rho`` (clipped to [0, 0.95]) [lags]."""
    r = min(max(float(rho), 0.0), 0.95) if math.isfinite(rho) else 0.0
    a = 4 * r * r / ((1 - r) ** 2 * (1 + r) ** 2)
    return 1.1447 * (a * n) ** (1 / 3)


def choose_block(draws, values, sectors) -> SectorBlock:
    """The block length from the data: :func:`lag_correlation` of the
    :func:`sector_influence` of ``values`` on i.i.d. ``draws``, Andrews' bandwidth, and
    the largest divisor of ``sectors`` not above it leaving :data:`MIN_BLOCKS` blocks."""
    S = int(sectors)
    rho = lag_correlation(sector_influence(draws, values)) if len(draws) > S else math.nan
    m = andrews_bandwidth(rho, S)
    ok = [L for L in range(1, S + 1) if S % L == 0 and S // L >= MIN_BLOCKS and L <= max(m, 1)]
    L = max(ok) if ok else 1
    return SectorBlock(block=L, blocks=S // L, lag1_correlation=rho, bandwidth=float(m), rule="auto")
