"""Settings of the κ estimator: :class:`KappaOptions`, checked when made."""

from __future__ import annotations

import math
from dataclasses import dataclass

from screening.errors import ParameterError, require_finite, require_positive
from screening.analysis.kappa.angular import check_block
from screening.analysis.kappa.graded import nu_of
from screening.analysis.kappa.selection import min_replicates

__all__ = ["KappaOptions"]


@dataclass(frozen=True)
class KappaOptions:
    """Settings of :func:`estimate_kappa`.  Lengths named ``*_layers`` are in units of
    the mean nearest-neighbour spacing s of the data; ``r_min``/``r_max`` are lengths.

    Attributes
    ----------
    method : {"both", "fit", "dipole"}
        Which estimator gives the verdict ("both": the fit's; κ² combines both).
    d0_mode : {"free", "fixed"}
        Amplitude of the fitted models: free (default: the first disk layers next to
        the inflated disk are not linear-elastic, so the imposed d0 is not the amplitude
        of the far field — measured on an N = 45 000, P = 50 run, fixing it pushes Eq. 1
        to χ²/dof = 54 where a free amplitude gives 2.1), or the imposed ``d0``.
    bins : int or None
        Fit bins over [r_min, r_max]; None: as many as keep each bin ``bin_layers``
        wide and ``min_per_bin`` full, at most ``max_bins``.
    r_min, r_max : float or None
        Analysed range [length]; default ``r_in + inner_layers s``, ``r_out -
        outer_layers s``.
    inner_layers, outer_layers, bin_layers, dipole_bin_layers : float
        See above; dipole bins are ``dipole_bin_layers s`` wide.
    min_per_bin, max_bins : int
    exclude_layers : tuple of float
        Extra exclusions next to r_min for the range scan [s].
    node_offsets : tuple of float
        Offsets of the node r_out for the node scan [s].
    windows : int
        Sliding windows for the local dipole ratio against r (Fig. 4).
    sectors, bootstrap, seed : int
        Angular sectors, bootstrap replicates (at least ``2/alpha``), random seed.
    sector_block : "auto" or int
        Adjacent sectors per block of the circular block bootstrap
        (:mod:`~screening.analysis.kappa.angular`): "auto" chooses it from the correlation
        between neighbouring sectors in the data (1, i.i.d. sectors, where there is none);
        an integer must divide ``sectors`` and leave at least 4 blocks.
    alpha : float
        Significance level of the rule (:mod:`~screening.analysis.kappa.selection`).
    fe_check : bool
        Solve the screened and elastic FE problems and compare them with the
        coarse-grained 2D field (:func:`fe_cross_check`).
    cg_width_layers, fe_h_layers : float
        Kernel width and mesh size of that check [s].
    graded : bool
        Also fit the graded-elastic and two-zone models (:mod:`~screening.analysis.kappa.graded`).
    lam_over_mu : float
        λ/μ of those models (> −1); a radial graded profile depends on it through
        ν = λ/(λ + 2μ), a homogeneous one (Eq. 1) does not.
    resolution : bool
        Find the smallest κ the run detects with 80 % power and the κ² bound
        (:mod:`~screening.analysis.kappa.resolution`).
    kappa_of_interest : float
        κ [1/length] an ``elastic`` verdict is ``inconclusive`` about when it lies below
        the detectable one; default the paper's 0.023 (the package's length unit).
    """

    method: str = "both"
    d0_mode: str = "free"
    bins: int | None = None
    r_min: float | None = None
    r_max: float | None = None
    inner_layers: float = 2.0
    outer_layers: float = 1.0
    bin_layers: float = 1.0
    dipole_bin_layers: float = 0.9
    min_per_bin: int = 30
    max_bins: int = 30
    exclude_layers: tuple = (0.0, 5.0, 10.0)
    node_offsets: tuple = (-1.0, -0.5, 0.5, 1.0)
    windows: int = 8
    sectors: int = 16
    bootstrap: int = 200
    seed: int = 0
    sector_block: int | str = "auto"
    alpha: float = 0.01
    fe_check: bool = True
    cg_width_layers: float = 2.7
    fe_h_layers: float = 3.6
    graded: bool = True
    lam_over_mu: float = 1.0
    resolution: bool = True
    kappa_of_interest: float = 0.023

    def __post_init__(self):
        nu_of(self.lam_over_mu)
        require_positive("kappa_of_interest", self.kappa_of_interest)
        if self.method not in ("both", "fit", "dipole"):
            raise ParameterError("method", f"must be fit, dipole or both, got {self.method!r}")
        if self.d0_mode not in ("fixed", "free"):
            raise ParameterError("d0", f"must be fixed or free, got {self.d0_mode!r}")
        if self.bins is not None and (isinstance(self.bins, bool) or int(self.bins) != self.bins
                                      or self.bins < 4):
            raise ParameterError("bins", f"must be an integer >= 4, got {self.bins!r}")
        if int(self.sectors) != self.sectors or self.sectors < 4:
            raise ParameterError("sectors", f"must be an integer >= 4, got {self.sectors}")
        if self.sector_block != "auto":
            check_block(self.sector_block, int(self.sectors))
        if not 0 < self.alpha < 1:
            raise ParameterError("alpha", f"must be in (0, 1), got {self.alpha}")
        need = min_replicates(self.alpha)
        if int(self.bootstrap) != self.bootstrap or self.bootstrap < need:
            raise ParameterError("bootstrap", f"must be an integer >= {need} for alpha = "
                                              f"{self.alpha} (the smallest bootstrap p is "
                                              f"1/(1 + B); it must stay below alpha), got "
                                              f"{self.bootstrap}")
        for name in ("bin_layers", "dipole_bin_layers", "cg_width_layers", "fe_h_layers"):
            require_positive(name, getattr(self, name))
        for name in ("inner_layers", "outer_layers"):
            if require_finite(name, getattr(self, name)) < 0:
                raise ParameterError(name, f"must be >= 0, got {getattr(self, name)}")
        if int(self.min_per_bin) != self.min_per_bin or self.min_per_bin < 3:
            raise ParameterError("min_per_bin", f"must be an integer >= 3, got {self.min_per_bin}")
        if int(self.max_bins) != self.max_bins or self.max_bins < 4:
            raise ParameterError("max_bins", f"must be an integer >= 4, got {self.max_bins}")
        if any(not math.isfinite(v) or v < 0 for v in self.exclude_layers):
            raise ParameterError("exclude_layers", f"must be finite and >= 0, got "
                                                   f"{self.exclude_layers}")
        if any(not math.isfinite(v) for v in self.node_offsets):
            raise ParameterError("node_offsets", f"must be finite, got {self.node_offsets}")
