"""Exceptions raised by `screening`.

Every user-facing check raises :class:`ParameterError` naming the parameter and the
allowed range, before any expensive work.  The library names its own parameters
(``n``, ``out``, ``executor``); the CLI maps a parameter to the flag that sets it
(:mod:`screening.cli.flags`) and turns the error into one line on stderr and a
non-zero exit status.
"""

from __future__ import annotations

import math

__all__ = ["ParameterError", "ResonanceError", "require_finite", "require_positive",
           "require_annulus"]


class ParameterError(ValueError):
    """A parameter is outside its allowed range.

    Parameters
    ----------
    name : str
        Name of the offending parameter as the function spells it (``r_in``, ``n``;
        a CLI command names its own flags, ``--kappa``).
    message : str
        What is allowed, e.g. ``"must satisfy 0 < r_in < r_out"``.
    """

    def __init__(self, name: str, message: str):
        self.name = name
        self.message = message
        super().__init__(f"{name}: {message}")


class ResonanceError(ParameterError):
    """The Dirichlet problem has no solution: κ sits on a resonance D(κ) = 0."""

    def __init__(self, name: str, message: str, index: int | None = None,
                 kappa_res: float | None = None):
        self.index = index
        self.kappa_res = kappa_res
        super().__init__(name, message)


def require_finite(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`ParameterError` if it is not finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be a finite real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(name, f"must be a finite real number, got {value!r}")
    return v


def require_positive(name: str, value: float) -> float:
    """Return ``float(value)`` or raise unless it is finite and > 0."""
    v = require_finite(name, value)
    if v <= 0:
        raise ParameterError(name, f"must be > 0, got {v!r}")
    return v


def require_annulus(r_in: float, r_out: float) -> tuple[float, float]:
    """Return ``(float(r_in), float(r_out))`` or raise unless both are finite and
    ``0 < r_in < r_out`` [length]."""
    r_in = require_positive("r_in", r_in)
    r_out = require_finite("r_out", r_out)
    if not r_in < r_out:
        raise ParameterError("r_in", f"must satisfy 0 < r_in < r_out, got r_in={r_in!r}, "
                                     f"r_out={r_out!r}")
    return r_in, r_out
