"""``screening resonances``: the first resonances κ_n of the annulus."""

from __future__ import annotations

from screening.cli.main import finite_float

__all__ = ["HELP", "add_arguments", "run", "format_text"]

HELP = "first N resonances kappa_n > 0 (zeros of D(kappa)) of the annulus r_in < r < r_out"


def add_arguments(parser):
    parser.add_argument("--r-in", type=finite_float, required=True, help="inner radius [length]")
    parser.add_argument("--r-out", type=finite_float, required=True, help="outer radius [length]")
    parser.add_argument("--count", type=int, default=5, help="number of resonances (>= 1)")


def run(args) -> dict:
    from screening.continuum.resonances import resonances

    return {"kappa": resonances(args.r_in, args.r_out, args.count)}


def format_text(result: dict) -> str:
    return "\n".join(f"kappa_{n} = {k:.17g}" for n, k in enumerate(result["kappa"], start=1))
