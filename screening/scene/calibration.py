r"""The calibrated a priori model of fem2d :math:`Q_p` on the polar quadrilaterals.

The constants are fitted by ``python -m benchmarks.calibration.calibrate_polar`` on a calibration family
(seed 7, not the benchmark's seed 15) and read from ``screening/data/polar_model.json``,
which records the command that regenerates it and where its numbers come from.  Per
order :math:`p` the error model is
:math:`e \approx A_\theta (2\pi/n_\theta)^{p+1} + C_r s^q` and the cost model
:math:`t \approx a\,\mathrm{cells}^\alpha (p+1)^\beta` [s].
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from importlib import resources
from types import MappingProxyType
from typing import Mapping

__all__ = ["PolarOrder", "PolarCost", "PolarModel", "polar_model", "DATA_FILE"]

DATA_FILE = "polar_model.json"


@dataclass(frozen=True)
class PolarOrder:
    r"""Error constants of one order: :math:`e \approx A_\theta (2\pi/n_\theta)^{p+1} +
    C_r s^q` (relative L2 error; :math:`s` the radial cell size in units of
    :math:`\min(r, 1/\kappa)`, dimensionless)."""

    a_theta: float
    c_r: float
    q: float


@dataclass(frozen=True)
class PolarCost:
    r"""Predicted seconds of one solve, :math:`a\,\mathrm{cells}^\alpha (p+1)^\beta`."""

    a: float
    alpha: float
    beta: float

    def seconds(self, cells, order):
        """Predicted wall time [s] of a solve of Q``order`` on ``cells`` cells."""
        return self.a * cells**self.alpha * (order + 1) ** self.beta


@dataclass(frozen=True)
class PolarModel:
    """The whole calibration: the orders (increasing), the cost model and the
    calibrated range (at least ``n_theta_min`` angles, radial step at most
    ``step_max``)."""

    orders: Mapping[int, PolarOrder]
    cost: PolarCost
    n_theta_min: int
    step_max: float


@functools.cache
def polar_model() -> PolarModel:
    """The model of ``screening/data/polar_model.json`` (read once)."""
    text = (resources.files("screening") / "data" / DATA_FILE).read_text()
    data = json.loads(text)
    orders = {int(p): PolarOrder(v["A_theta"], v["C_r"], v["q"])
              for p, v in sorted(data["orders"].items(), key=lambda kv: int(kv[0]))}
    cost = data["cost"]
    return PolarModel(orders=MappingProxyType(orders),
                      cost=PolarCost(cost["a"], cost["alpha"], cost["beta"]),
                      n_theta_min=int(data["n_theta_min"]), step_max=float(data["step_max"]))
