"""Several samples of one scene, the typed input of a pooled analysis: :class:`Samples`.

``estimate_kappa(Samples(...), r_in=..., r_out=...)`` analyses them together
(:mod:`~screening.analysis.kappa.pooled`): one verdict, κ² with an error that carries the
sample-to-sample spread, the per-sample values and a test of whether they agree.
"""

from __future__ import annotations

from dataclasses import dataclass

from screening.errors import ParameterError

__all__ = ["Sample", "Samples"]


@dataclass(frozen=True)
class Sample:
    """One sample (one packing, one perturbation) of the scene.

    Attributes
    ----------
    positions, displacements : (N, 2) arrays
        Reference positions and displacements [length], as for
        :func:`~screening.analysis.kappa.estimator.estimate_kappa`.
    mask : (N,) bool array, optional
        Particles to use (e.g. False for rattlers).
    centre : (2,) sequence, optional
        This sample's centre [length]; default: fitted to its positions.
    label : str
        A name for the reports (e.g. the file).
    """

    positions: object
    displacements: object
    mask: object = None
    centre: object = None
    label: str = ""


@dataclass(frozen=True)
class Samples:
    """Samples of one scene (same r_in, r_out and perturbation), at least two.

    Attributes
    ----------
    items : tuple of Sample
    d0 : float, optional
        The imposed d(r_in) [length] (needed only with ``d0_mode="fixed"``).
    """

    items: tuple
    d0: float | None = None

    def __post_init__(self):
        items = tuple(self.items)
        object.__setattr__(self, "items", items)
        if len(items) < 2:
            raise ParameterError("samples", f"a pooled analysis needs at least 2 samples, got "
                                            f"{len(items)}")
        bad = [i for i, s in enumerate(items) if not isinstance(s, Sample)]
        if bad:
            raise ParameterError("samples", f"must be Sample records; items {bad} are not")

    def __len__(self):
        return len(self.items)

    def labels(self):
        """The samples' labels (``sample i`` where none was given)."""
        return tuple(s.label or f"sample {i}" for i, s in enumerate(self.items))
