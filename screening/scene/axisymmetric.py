r"""The two 1D models of an axisymmetric scene: the closed form (homogeneous
material) and the radial model (any material), each wrapped as a :class:`Result`."""

from __future__ import annotations

import time

import numpy as np

from screening.errors import ParameterError
from screening.continuum.resonances import resonance_amplification
from screening.scene.estimate import radial_reference
from screening.scene.scene import Result

__all__ = ["solve_closed_form", "solve_radial_model"]


def solve_closed_form(scene, tol):
    r"""Eq. 1 / Eq. 2 / I1-K1 with its rounding bound
    :math:`10\epsilon(1 + A + r_{in}/(r_{out}-r_{in}))`, measured against 50-digit
    references (``A`` the resonance amplification); a ``tol`` below it is refused."""
    t0 = time.perf_counter()
    f = scene.closed_form()
    amp = resonance_amplification(scene.r_in, scene.r_out, scene.profile_kappa2)
    est = 10 * np.finfo(float).eps * (1 + amp + scene.r_in / (scene.r_out - scene.r_in))
    if not est <= tol:
        raise ParameterError("tol", f"{tol:g} is below the closed form's rounding bound "
                                    f"{est:.2g} (resonance amplification {amp:.3g}); ask "
                                    f"for tol >= {est:.1g}")
    total = time.perf_counter() - t0
    times = {"mesh": 0.0, "assemble": 0.0, "solve": total, "estimate": 0.0,
             "total": total}
    return Result(model="closed-form", dofs=0, time_s=times, error_estimate=est,
                  error_kind="closed form: rounding bound 10 eps (1 + A + r_in/(r_out - "
                             "r_in)), A the resonance amplification (measured against "
                             "50-digit references)",
                  tol=tol, field=f, scene=scene, info={"amplification": amp})


def solve_radial_model(scene, tol):
    """The Chebyshev radial model; it is so cheap that it always aims at 1e-12 and
    accepts ``tol``."""
    t0 = time.perf_counter()
    f = radial_reference(scene, min(tol, 1e-12), tol)
    total = time.perf_counter() - t0
    times = {"mesh": 0.0, "assemble": f.timings["assemble"], "solve": f.timings["solve"],
             "estimate": 0.0, "total": total}
    return Result(model="radial", dofs=f.n + 1, time_s=times,
                  error_estimate=f.error_estimate,
                  error_kind="radial: max|f_N - f_N'|/max|f| (Chebyshev, N vs N/1.5)",
                  tol=tol, field=f, scene=scene,
                  info={"n": f.n, "variable": f.variable})
