"""Typed blocks of a :class:`~screening.analysis.kappa.result.KappaResult`.

Each block is a frozen dataclass whose fields are, in order, the keys of its part of
``KappaResult.to_dict()``; :meth:`Block.to_dict` turns it back into that dict (a field
made with :func:`optional` is left out while it is None, as the key was before the
blocks were typed).  Maps keyed by model name (``chi2``, ``amplitude``, ...) stay dicts.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

__all__ = ["Block", "optional", "plain", "FitBlock", "DipoleBlock", "Combined", "SectorRow",
           "Heterogeneity", "SectorTable", "ScanEntry", "SceneBlock", "Rotation", "Selection",
           "FECheck", "COMBINE_RULE", "DIPOLE_METHOD"]

_OMIT_NONE = {"omit_none": True}

COMBINE_RULE = ("inverse-variance mean of the signed kappa2 of fit and dipole, the variances "
                "from a parametric world (the profiles plus independent normal noise of each "
                "bin's own error); error from "
                "the combined values of the shared replicates, times sqrt(S/(S-1)) sqrt(nu/(nu-2)), "
                "nu = S - 1")
DIPOLE_METHOD = ("weak-form ratio of window-weighted dipole and displacement fluxes; "
                 "aggregate over one full-range and two half-range windows")
HETEROGENEITY_MEANING = (
    "chi2 per bin of the sector profiles about the mean profile with independent-particle "
    "errors: 1 for independent noise, larger for spatially correlated noise or a misfit in "
    "some directions; compare the sectors' residuals with each other")
SECTOR_ANGLES = ("theta = atan2(y - y_c, x - x_c) in degrees, sector s covers "
                 "[-180 + 360 s/S, -180 + 360 (s+1)/S)")


def optional():
    """A field that defaults to None and is left out of :meth:`Block.to_dict` while None."""
    return field(default=None, metadata=_OMIT_NONE)


def plain(value):
    """``value`` with every block in it (also inside dicts, lists, tuples) as its dict."""
    if isinstance(value, Block):
        return value.to_dict()
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


class Block:
    """Mixin of the blocks: :meth:`to_dict` in field order."""

    def to_dict(self) -> dict:
        """The block as a dict, keys in field order (numpy values kept as they are)."""
        return {f.name: plain(getattr(self, f.name)) for f in fields(self)
                if not (f.metadata.get("omit_none") and getattr(self, f.name) is None)}


@dataclass(frozen=True)
class FitBlock(Block):
    """The profile-fit estimator: the rule's verdict on the four models, κ² of the better
    κ family with its bootstrap error, and the fits' χ², goodness and amplitudes.

    Lengths in the data's unit; κ² [1/length²], amplitudes [length]; ``chi2``,
    ``chi2_dof``, ``goodness_p`` and ``amplitude`` map model name -> value.
    """

    model: str
    kappa2: float
    kappa: float | None
    kappa2_err: float
    kappa_err: float | None
    kappa_model: str
    kappa_at_search_edge: bool
    score: float
    p_value: float
    statistic: dict
    p_values: dict
    test: str
    replicates: int
    p_min: float
    chi2: dict
    chi2_dof: dict
    goodness_p: dict
    goodness_p_null_world: float
    amplitude: dict
    elastic_compliant_coefficients: list
    range: list
    bins: int
    d0: str
    #: how the sectors were resampled (:class:`~screening.analysis.kappa.angular.SectorBlock`)
    sector_block: object = None
    #: the studentised 1σ interval (:class:`~screening.analysis.kappa.studentized.SkewInterval`)
    interval: object = optional()


@dataclass(frozen=True)
class DipoleBlock(Block):
    """The dipole estimator: aggregate κ² [1/length²], its verdict and error, and the
    sliding-window fluxes (centres and half widths [length]) behind the local κ²."""

    model: str
    p_value: float
    kappa2: float
    kappa: float | None
    kappa2_err: float
    kappa_err: float | None
    range: list
    bin_width: float
    window_centres: object
    window_half_width: object
    local_kappa2: object
    dipole_flux: object
    displacement_flux: object
    dipole_flux_err: object
    method: str = DIPOLE_METHOD
    #: the studentised 1σ interval (:class:`~screening.analysis.kappa.studentized.SkewInterval`)
    interval: object = optional()


@dataclass(frozen=True)
class Combined(Block):
    """Per-replicate combination of fit and dipole (:func:`~screening.analysis.kappa.bootstrap.
    combine`): κ² [1/length²], its error, the weights (fit, dipole), their correlation."""

    kappa2: float
    kappa2_err: float
    weights: list
    correlation: float
    replicates: int
    rule: str = COMBINE_RULE
    #: the studentised 1σ interval (:class:`~screening.analysis.kappa.studentized.SkewInterval`)
    interval: object = optional()


@dataclass(frozen=True)
class SectorRow(Block):
    """One angular sector: its angles [deg], signed κ² [1/length²] of the better κ family
    there, the residual χ² per bin of the verdict's model and that relative to the median."""

    sector: int
    theta_deg: list
    kappa2: float
    residual_chi2_per_bin: float
    count: int
    residual_relative: float


@dataclass(frozen=True)
class Heterogeneity(Block):
    """χ² per bin of the sector profiles about the mean profile (no p-value: see ``meaning``)."""

    chi2_dof: float
    meaning: str = HETEROGENEITY_MEANING


@dataclass(frozen=True, kw_only=True)
class SectorTable(Block):
    """κ² and residual per angular sector (:class:`SectorRow`), and their scatter."""

    kappa_model: str = "signed: the better of screened/localised in each sector"
    global_kappa_model: str
    residual_model: str
    rows: tuple
    heterogeneity: Heterogeneity
    angles: str = SECTOR_ANGLES


@dataclass(frozen=True, kw_only=True)
class ScanEntry(Block):
    """The rule on a changed analysis: a range-scan entry has ``r_min`` [length] and
    ``exclude_layers`` [s], a node-scan entry ``r_out`` [length] and ``offset_layers`` [s]."""

    r_min: float | None = optional()
    exclude_layers: float | None = optional()
    r_out: float | None = optional()
    offset_layers: float | None = optional()
    model: str
    score: float
    p_value: float
    kappa2: float
    kappa2_best_family: float
    kappa_model: str
    goodness_p: float
    chi2_dof: dict


@dataclass(frozen=True)
class SceneBlock(Block):
    """Scene radii, imposed d0 and fit range [length]; with the particles (not for
    :func:`~screening.analysis.kappa.binned.analyse_binned`) the centre [length], how it
    was found and the mean spacing s [length]."""

    r_in: float
    r_out: float
    d0: float | None
    range: list
    centre: list | None = optional()
    centre_rule: str | None = optional()
    spacing: float | None = optional()


@dataclass(frozen=True)
class Rotation(Block):
    """The rigid rotation removed: angle [rad] and the mean azimuthal displacement after."""

    angle: float
    mean_d_theta: float
    fitted_on: str = "particles inside [r_in, r_out]"


@dataclass(frozen=True)
class Selection(Block):
    """Particles given, masked out, inside the annulus, analysed, inside the fit range."""

    given: int
    masked_out: int
    in_annulus: int
    analysed: int
    in_range: int
    rotation_removed: Rotation


@dataclass(frozen=True)
class FECheck(Block):
    """Relative L2 residuals of the screened and elastic FE solutions against the
    coarse-grained field (None on a resonance), with κ² [1/length²], the mesh's dofs,
    kernel width and mesh size [length], and the residual the coarse-grained noise alone
    leaves (``expected``, :func:`~screening.analysis.kappa.fecheck.noise_norm2`)."""

    kappa2: float
    dofs: int
    width: float
    h: float
    screened: float | None
    elastic: float | None
    expected: float | None = optional()
    meaning: str | None = optional()
