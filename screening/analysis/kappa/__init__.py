r"""κ from a displacement field: is the response elastic or dipole-screened?

Two estimators, as in the paper, on the angular profile of the radial displacement
after the rigid rotation is removed, with one significance rule and a sector bootstrap:

:mod:`~screening.analysis.kappa.models`
    The four candidate models (Eq. 1, A r + B/r, Eq. 2 with κ² > 0, the κ² < 0 form) and
    their weighted least-squares fit to a binned profile.
:mod:`~screening.analysis.kappa.graded`
    Elastic null models with moduli varying in r, fitted beside the four and tested
    against Eq. 1 (not part of the verdict): a power law in r, moduli ∝ P(r)^(1/3) from
    the contact forces, and a two-zone medium (a core r < r_p with its own modulus).
:mod:`~screening.analysis.kappa.graded_block`
    Their test against Eq. 1 on the verdict's replicates (``KappaResult.graded``).
:mod:`~screening.analysis.kappa.pressure`
    The radial pressure profile P(r) of a packing from its contact forces.
:mod:`~screening.analysis.kappa.dipole`
    The weak-form ratio of the dipole and displacement fluxes.
:mod:`~screening.analysis.kappa.selection`
    The significance rule (likelihood ratio against Eq. 1, calibrated by a sector
    bootstrap in the null world) and the goodness of fit.
:mod:`~screening.analysis.kappa.bootstrap`
    Shared sector resamples and the per-replicate combination of fit and dipole.
:mod:`~screening.analysis.kappa.fitting`
    The models and the rule on a profile and its replicates, κ from κ².
:mod:`~screening.analysis.kappa.binned`
    :func:`analyse_binned`: estimators, bootstrap and verdict on per-sector sums.
:mod:`~screening.analysis.kappa.sectors`
    κ² and residual per angular sector.
:mod:`~screening.analysis.kappa.scans`
    The verdict with more inner layers excluded and with the node r_out moved.
:mod:`~screening.analysis.kappa.fecheck`
    The FE cross-check against the coarse-grained 2D field.
:mod:`~screening.analysis.kappa.annulus`
    The particles analysed: centre, mean spacing, annulus, rotation removed.
:mod:`~screening.analysis.kappa.estimator`
    :func:`estimate_kappa`: the whole estimator on particles.
:mod:`~screening.analysis.kappa.options`, :mod:`~screening.analysis.kappa.result`,
:mod:`~screening.analysis.kappa.blocks`
    :class:`KappaOptions`; :class:`KappaResult` and its typed blocks.
:mod:`~screening.analysis.kappa.samples`, :mod:`~screening.analysis.kappa.pooled`,
:mod:`~screening.analysis.kappa.pooling`
    Several samples of one scene (:class:`Samples`) analysed together: one verdict, κ²
    with the sample-to-sample spread in its error, the per-sample values and their
    heterogeneity test; :func:`pool_values` for per-sample estimates alone.
:mod:`~screening.analysis.kappa.injection`
    :func:`inject_screened`: a screened signal added to a measured run.
:mod:`~screening.analysis.kappa.readers`
    LAMMPS dumps (``compute displace/atom``, or a before/after pair) and the package's
    own ``.npz``.
:mod:`~screening.analysis.kappa.synthetic`
    Synthetic binned data with known κ, for tests and calibration.

See ``docs/kappa.md`` for the method and its calibration.
"""

from screening.analysis.kappa.annulus import fit_centre, mean_spacing
from screening.analysis.kappa.binned import analyse_binned
from screening.analysis.kappa.bootstrap import combine, sector_draws
from screening.analysis.kappa.dipole import DipoleWindows
from screening.analysis.kappa.estimator import estimate_kappa
from screening.analysis.kappa.fecheck import fe_cross_check
from screening.analysis.kappa.graded import GRADED_MODELS, GradedFitter
from screening.analysis.kappa.injection import inject_screened
from screening.analysis.kappa.models import KAPPA_MODELS, MODELS, ModelFit, ProfileFitter
from screening.analysis.kappa.options import KappaOptions
from screening.analysis.kappa.pooled import PooledKappaResult, SampleSummary, analyse_pooled
from screening.analysis.kappa.pooling import PooledValue, pool_values
from screening.analysis.kappa.pressure import pressure_profile
from screening.analysis.kappa.readers import (ParticleData, particle_data, read, read_dump_pair,
                                              read_inflation, read_lammps_dump)
from screening.analysis.kappa.result import KappaResult
from screening.analysis.kappa.samples import Sample, Samples
from screening.analysis.kappa.selection import NO_FIT_P, RULE, decide, decide_dipole

__all__ = ["MODELS", "KAPPA_MODELS", "ModelFit", "ProfileFitter", "DipoleWindows",
           "KappaOptions", "KappaResult", "estimate_kappa", "analyse_binned", "fit_centre",
           "mean_spacing", "fe_cross_check", "inject_screened", "ParticleData", "read",
           "read_lammps_dump", "read_dump_pair", "read_inflation", "particle_data",
           "NO_FIT_P", "RULE", "decide", "decide_dipole", "combine", "sector_draws",
           "GRADED_MODELS", "GradedFitter", "pressure_profile", "Sample", "Samples",
           "PooledKappaResult", "SampleSummary", "analyse_pooled", "PooledValue", "pool_values"]
