"""``screening profile``: the closed-form radial solution at chosen radii."""

from __future__ import annotations

import numpy as np

from screening.cli.main import finite_float
from screening.errors import ParameterError

__all__ = ["HELP", "add_arguments", "add_kappa_arguments", "kappa", "run", "format_text"]

HELP = "closed-form profile, divergence and dipole/displacement fluxes of the annulus scene"


def add_arguments(parser):
    parser.add_argument("--r-in", type=finite_float, required=True, help="inner radius [length]")
    parser.add_argument("--r-out", type=finite_float, required=True, help="outer radius [length]")
    parser.add_argument("--d0", type=finite_float, required=True,
                        help="displacement imposed on the inner circle [length]")
    add_kappa_arguments(parser)
    parser.add_argument("--load", choices=("radial", "rotation"), default="radial",
                        help="inner datum d0 r̂ (radial) or d0 θ̂ (rotation); for rotation "
                             "--kappa/--kappa2 is the transverse κ_T")
    parser.add_argument("--r", type=finite_float, nargs="+", required=True, metavar="R",
                        help="radii in [r_in, r_out] at which to evaluate")


def add_kappa_arguments(parser):
    """--kappa K (>= 0) or --kappa2 K2 (signed), exactly one (checked by kappa2_from_args)."""
    parser.add_argument("--kappa", type=finite_float, help="κ >= 0 [1/length] (κ² = K²)")
    parser.add_argument("--kappa2", type=finite_float,
                        help="signed κ² [1/length²]; < 0 gives the localised I1/K1 solution")


def kappa2_from_args(args) -> float:
    """Signed κ² from exactly one of ``--kappa`` / ``--kappa2``."""
    if (args.kappa is None) == (args.kappa2 is None):
        raise ParameterError("--kappa/--kappa2", "give exactly one of --kappa K (K >= 0) "
                                                 "or --kappa2 K2")
    if args.kappa is not None:
        if args.kappa < 0:
            raise ParameterError("--kappa", f"must be >= 0, got {args.kappa!r} (use --kappa2 "
                                            "< 0 for imaginary kappa)")
        return args.kappa**2
    return args.kappa2


def run(args) -> dict:
    from screening.continuum.theory import RadialSolution

    kappa2 = kappa2_from_args(args)
    sol = RadialSolution(args.r_in, args.r_out, args.d0, kappa2, load=args.load)
    r = np.asarray(args.r, dtype=float)
    return {
        "r": r,
        "d": sol.displacement(r),
        "divergence": sol.divergence(r),
        "dipole_flux": sol.dipole_flux(r),
        "displacement_flux": sol.displacement_flux(r),
        "kappa2": kappa2,
        "load": args.load,
    }


def format_text(result: dict) -> str:
    comp = "d_r" if result["load"] == "radial" else "d_theta"
    lines = [f"load = {result['load']}, kappa^2 = {result['kappa2']:.10g}",
             f"{'r':>14} {comp:>22} {'div d':>22} {'dipole flux':>22} {'disp. flux':>22}"]
    for row in zip(result["r"], result["d"], result["divergence"], result["dipole_flux"],
                   result["displacement_flux"]):
        lines.append(" ".join(f"{v:22.15g}" if i else f"{v:14.8g}" for i, v in enumerate(row)))
    return "\n".join(lines)
