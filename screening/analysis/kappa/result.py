"""The outcome of the κ estimator: :class:`KappaResult`, and its JSON layout.

Its blocks are typed (:mod:`~screening.analysis.kappa.blocks`,
:class:`~screening.analysis.kappa.graded_block.GradedBlock`); :meth:`KappaResult.to_dict`
gives the dict the CLI and the sweep write, key for key as before they were typed.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from screening.analysis.coarse import RadialProfile
from screening.analysis.kappa.blocks import (Combined, DipoleBlock, FECheck, FitBlock, SceneBlock,
                                             SectorTable, Selection, plain)
from screening.analysis.kappa.graded_block import GradedBlock
from screening.analysis.kappa.options import KappaOptions
from screening.analysis.kappa.resolution import Resolution
from screening.analysis.kappa.selection import RULE
from screening.provenance import _jsonable

__all__ = ["KappaResult", "PROFILE_KEYS"]

# fields added after the first JSON layout; their keys follow the fixed layout
ADDED = ("warnings", "resolution")

# key order of the profile in the JSON (RadialProfile has edges first)
PROFILE_KEYS = ("r", "d_r", "d_r_err", "d_theta", "d_theta_err", "count", "edges")


@dataclass(frozen=True)
class KappaResult:
    """Outcome of :func:`~screening.analysis.kappa.estimator.estimate_kappa` (lengths in
    the unit of the positions).

    Attributes
    ----------
    model : str
        Verdict: ``"elastic"``, ``"elastic_compliant"``, ``"screened"``,
        ``"localised"``, or ``"no_fit"`` when the chosen model's goodness-of-fit p is
        below 1e-3 (then ``best_model`` is the one chosen and ``sectors`` says where it fails).
    kappa : float or None
        κ [1/length]: sqrt(kappa2) for ``"screened"``, 0 for the elastic verdicts, None
        for ``"localised"`` (κ² < 0) and ``"no_fit"``.
    kappa2 : float or None
        Signed κ² [1/length²] of the verdict (combined estimate), 0 for elastic, None
        for ``"no_fit"``.
    kappa2_err : float
        1σ error of the combined κ² of the best κ family [1/length²] (also for an
        elastic verdict: the resolution).
    kappa_err : float or None
        Error of κ from that of κ².
    p_value : float
        Bootstrap p of the verdict's test against Eq. 1.
    best_model : str
        The model the rule chose (= ``model`` unless ``"no_fit"``).
    goodness_p : float
        Goodness-of-fit p of ``best_model`` against its own null-world replicates
        (:func:`~screening.analysis.kappa.selection.goodness_bootstrap`).
    fit : FitBlock
    dipole : DipoleBlock
    combined : Combined
        The two estimators and their per-replicate combination.
    sectors : SectorTable or None
        κ² and the residual of ``best_model`` per angular sector, with the sector angles.
    range_scan, node_scan : tuple of ScanEntry
        The rule with more inner layers excluded, and with the node r_out moved.
    profile : RadialProfile or None
        The binned profile.
    scene : SceneBlock or None
        centre, r_in, r_out, d0, spacing, range.
    selection : Selection or None
        Particles given, masked, in the annulus, analysed; the removed rotation (None
        from :func:`~screening.analysis.kappa.binned.analyse_binned`).
    fe_check : FECheck or None
        FE residuals of the screened and elastic solutions.
    graded : GradedBlock or None
        The graded-elastic (``graded_power``: α; ``graded_pressure``: moduli ∝ P(r)^(1/3),
        only with a pressure profile) and ``two_zone`` (r_p, ratio) fits, each with
        χ²/dof and its p against Eq. 1 (:func:`~screening.analysis.kappa.graded_block.graded_block`);
        None with ``graded=False``.
    options : KappaOptions
        The settings.
    rule : str
        The significance rule.
    warnings : tuple of str
        What the input checks flagged without refusing (e.g. a given centre far from the
        fitted one, :func:`~screening.analysis.kappa.inputs.centre_warning`).
    resolution : Resolution or None
        The smallest κ the run detects with 80 % power, the 95 % upper bound on κ² and
        the ``inconclusive`` flag (:mod:`~screening.analysis.kappa.resolution`); None
        with ``resolution=False``.
    """

    model: str
    kappa: float | None
    kappa2: float | None
    kappa2_err: float
    kappa_err: float | None
    p_value: float
    best_model: str
    goodness_p: float
    fit: FitBlock
    dipole: DipoleBlock
    combined: Combined
    sectors: SectorTable | None = None
    range_scan: tuple = ()
    node_scan: tuple = ()
    profile: RadialProfile | None = None
    scene: SceneBlock | None = None
    selection: Selection | None = None
    fe_check: FECheck | None = None
    graded: GradedBlock | None = None
    options: KappaOptions = field(default_factory=KappaOptions)
    rule: str = RULE
    warnings: tuple = ()
    resolution: Resolution | None = None

    def to_dict(self) -> dict:
        """JSON-able dict (numpy arrays as lists, NaN as None), with ``r_in``, ``r_out``,
        ``d0`` and ``rotation_removed`` also at the top level; a block that is None is
        ``{}`` (``fe_check``: None)."""
        blocks = {
            "sectors": self.sectors, "range_scan": list(self.range_scan),
            "node_scan": list(self.node_scan),
            "profile": {} if self.profile is None else
            {k: getattr(self.profile, k) for k in PROFILE_KEYS},
            "scene": self.scene, "selection": self.selection, "fe_check": self.fe_check,
            "graded": self.graded,
            "options": {f.name: getattr(self.options, f.name) for f in fields(self.options)},
        }
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ADDED}
        out.update({k: ({} if v is None and k != "fe_check" else v) for k, v in blocks.items()})
        out = _jsonable(plain(out))
        out.update(r_in=_get(self.scene, "r_in"), r_out=_get(self.scene, "r_out"),
                   d0=_get(self.scene, "d0"), n_particles=_get(self.selection, "analysed"),
                   rotation_removed=_jsonable(plain(_get(self.selection, "rotation_removed"))))
        # keys added after the layout was fixed go last, so the earlier ones keep their order
        out.update(_jsonable(plain({k: getattr(self, k) for k in ADDED})))
        return out


def _get(block, name):
    return None if block is None else getattr(block, name)
