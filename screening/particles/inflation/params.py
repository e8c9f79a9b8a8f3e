"""Parameters of one inflation, and the identity of the inflated state they define."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from screening.errors import ParameterError, require_positive
from screening.particles.inflation.protocols import (DEFAULT_PROTOCOL, PROTOCOLS, STAGED_FIRE, STEP_DAMPED,
                                                    STEP_FIRE)
from screening.particles.lammps import input as li

__all__ = ["CENTRAL", "DEFAULT_BY", "DEFAULT_HANDOVER", "DISTRIBUTED", "FINISHES", "FIRE_FINISH", "GROWTHS",
           "InflateParams", "NEWTON_FINISH", "STAGED_STAGES", "legacy_identity"]

STAGED_STAGES = 5
DEFAULT_BY = 0.25
# what grows: the central disk (docs/physics.md), or every disk by the research group's
# profile (screening.particles.inflation.distributed)
CENTRAL, DISTRIBUTED = "central", "distributed"
GROWTHS = (CENTRAL, DISTRIBUTED)
# default hand-over of step-damped to FIRE, in units of P d̄ (0: all damped): at N =
# 2000 it ends 1e-6..8e-6 (rms) from the all-damped end state, where moving the start
# by 1e-10 moves the end by 0.1-0.2 (benchmarks/results/damped_dt_n2000_p0.4.md)
DEFAULT_HANDOVER = 1e-2
# how a FIRE relaxation ends: FIRE to the tolerance, or FIRE to a loose tolerance and
# then Newton's method (screening.particles.inflation.finish)
FIRE_FINISH, NEWTON_FINISH = "fire", "newton"
FINISHES = (FIRE_FINISH, NEWTON_FINISH)


@dataclass(frozen=True)
class InflateParams:
    """Parameters of one inflation.

    Attributes
    ----------
    by : float or None
        Relative growth of the central-disk radius, ``r_c_after = r_c (1 + by)``;
        0 < by <= 1; ``None``: :data:`DEFAULT_BY` (0.25).  ``growth="distributed"``
        takes none (its amplitude is fixed by the profile).
    protocol : str
        One of :data:`~screening.particles.inflation.protocols.PROTOCOLS` (its module
        docstring).
    stages : int or None
        Equal radius steps; ``None``: 5 for ``staged-fire``, 1 for the step protocols
        (which take no other value).
    force_tol : float or None
        Max |net contact force| per disk at the end of each stage (force units);
        ``None``: the packing's.
    kn_wall : float or None
        Hertz stiffness of the wall during the inflation (force/length^1.5); ``None``:
        the packing's.  Another value re-relaxes the packing with it first.
    dt : float or None
        Time step of ``step-damped`` (LAMMPS time units); ``None``:
        :data:`screening.particles.lammps.input.DAMPED_DT`.  Not used by the FIRE protocols.
    handover : float or None
        ``step-damped`` only: hand over to FIRE once max |contact force| and
        √(kinetic energy per disk) are below ``handover · P d̄`` (P the smaller of the
        packing's and the current pressure, d̄ the mean diameter); 0: damped to the
        end; ``None``:
        :data:`DEFAULT_HANDOVER` (0.01).
    growth : str
        ``"central"`` (default): the central disk grows by ``by``.  ``"distributed"``:
        the central disk stays, every disk radius is multiplied by g(r) of
        :func:`screening.particles.inflation.distributed.radius_factor` at its position
        before the inflation (one step: ``step-fire`` or ``step-damped``).
    finish : str
        ``"fire"`` (default): FIRE relaxes to ``force_tol``.  ``"newton"``
        (``step-fire`` only, serial only): FIRE to max |F| < 1e-3, then the Newton finish
        of :mod:`screening.particles.newton` to ``force_tol``, with FIRE taking over
        from the 1e-3 state where Newton does not converge
        (:mod:`screening.particles.inflation.finish`).
    """

    by: float | None = None
    protocol: str = DEFAULT_PROTOCOL
    stages: int | None = None
    force_tol: float | None = None
    kn_wall: float | None = None
    dt: float | None = None
    handover: float | None = None
    growth: str = CENTRAL
    finish: str = FIRE_FINISH

    def _by(self) -> float | None:
        if self.growth not in GROWTHS:
            raise ParameterError("growth", f"must be one of {list(GROWTHS)}, got {self.growth!r}")
        if self.growth == DISTRIBUTED:
            if self.by is not None:
                raise ParameterError("by", f"applies to growth {CENTRAL!r} only (the distributed profile "
                                     f"has a fixed amplitude), got {self.by!r}")
            if self.stages not in (None, 1):
                raise ParameterError("stages", "growth 'distributed' is one step: stages must be 1 or None, "
                                     f"got {self.stages!r}")
            return None
        by = require_positive("by", DEFAULT_BY if self.by is None else self.by)
        if by > 1.0:
            raise ParameterError("by", f"must be in (0, 1], got {self.by!r}")
        return float(by)

    def validated(self) -> "InflateParams":
        by = self._by()
        if self.protocol not in PROTOCOLS:
            raise ParameterError("protocol", f"must be one of {list(PROTOCOLS)}, got {self.protocol!r}")
        staged = self.protocol == STAGED_FIRE
        # the distributed growth is one step: the default staged-fire becomes step-fire
        default_stages = STAGED_STAGES if staged and self.growth == CENTRAL else 1
        stages = default_stages if self.stages is None else self.stages
        if not isinstance(stages, (int, np.integer)) or not (1 <= stages <= 1000):
            raise ParameterError("stages", f"must be an integer in 1..1000, got {self.stages!r}")
        if not staged and stages != 1:
            raise ParameterError("stages", f"protocol {self.protocol} is one step: stages must be 1 or None, "
                                 f"got {self.stages!r}")
        if self.force_tol is not None:
            require_positive("force_tol", self.force_tol)
        if self.kn_wall is not None:
            require_positive("kn_wall", self.kn_wall)
        damped = self.protocol == STEP_DAMPED
        if not damped and (self.dt is not None or self.handover is not None):
            raise ParameterError("dt" if self.dt is not None else "handover",
                                 f"applies to protocol step-damped only, not {self.protocol}")
        dt = li.DAMPED_DT if self.dt is None else require_positive("dt", self.dt)
        handover = DEFAULT_HANDOVER if self.handover is None else float(self.handover)
        if damped and not (0.0 <= handover < 1.0):
            raise ParameterError("handover", f"must be in [0, 1) (units of P d̄), got {self.handover!r}")
        # one FIRE stage is step-fire, whichever name asked for it: one identity per state
        protocol = STEP_FIRE if staged and stages == 1 else self.protocol
        self._check_finish(protocol)
        return dataclasses.replace(self, by=by, protocol=protocol, stages=int(stages),
                                   dt=float(dt) if damped else None, handover=handover if damped else None)

    def _check_finish(self, protocol: str) -> None:
        if self.finish not in FINISHES:
            raise ParameterError("finish", f"must be one of {list(FINISHES)}, got {self.finish!r}")
        if self.finish == NEWTON_FINISH and protocol != STEP_FIRE:
            raise ParameterError("finish", f"'newton' applies to protocol {STEP_FIRE} only (one FIRE "
                                 f"relaxation to finish), not {protocol}")

    def identity(self, force_tol: float, kn_wall: float) -> dict:
        """Everything that defines the inflated state (``validated()`` first)."""
        ident = {"protocol": self.protocol, "by": self.by, "stages": self.stages, "force_tol": force_tol,
                 "kn_wall": kn_wall}
        if self.growth != CENTRAL:  # the central growth's identity predates the field
            ident["growth"] = self.growth
        if self.finish != FIRE_FINISH:  # as the FIRE finish's
            ident["finish"] = self.finish
        if self.protocol == STEP_DAMPED:
            m = li.METHODS["damped"]
            ident.update(dt=self.dt, viscous=m.viscous, gamma_n=m.gamma_n, handover=self.handover,
                         handover_pressure="min(before, current)")
        return ident


def legacy_identity(ident: dict, kn_wall: float) -> dict:
    """The identity of an inflation written before protocols were recorded (by,
    stages, force_tol only: always FIRE, the packing's wall)."""
    if "protocol" in ident:
        return ident
    return {"protocol": STAGED_FIRE if ident.get("stages") != 1 else STEP_FIRE, **ident, "kn_wall": kn_wall}
