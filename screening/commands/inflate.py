"""``screening inflate``: inflate the central disk of a packing, record displacements."""

from __future__ import annotations

import argparse

from ..cli import finite_float

HELP = "inflate the central disk of a packing made by 'screening pack'"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", metavar="DIR", help="folder of a finished 'screening pack' run")
    parser.add_argument("--by", type=finite_float, default=0.25,
                        help="relative growth of the central-disk radius (default 0.25)")
    parser.add_argument("--stages", type=int, default=5, help="equal radius steps (default 5)")
    parser.add_argument("--force-tol", type=finite_float, default=None,
                        help="force tolerance (default: the packing's)")
    parser.add_argument("--force", action="store_true", help="recompute a finished inflation")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")


def run(args) -> dict:
    from .pack import _quiet_if_not_mpi_root

    if _quiet_if_not_mpi_root():
        args.quiet = True
    from ..inflation import InflateParams, inflate
    from .pack import _stderr

    r = inflate(args.dir, InflateParams(by=args.by, stages=args.stages, force_tol=args.force_tol),
                force=args.force, progress=None if args.quiet else _stderr)
    keys = ["d0", "pressure_after", "fmax", "force_evaluations", "wall_time_s", "pressure_before",
            "pressure_wall_after", "pressure_centre_after", "r_c", "r_c_after", "rigid_rotation", "dir", "reused"]
    return {k: r[k] for k in keys if k in r}


def format_text(r: dict) -> str:
    return (f"inflated central disk r_c {r['r_c']:.5g} -> {r['r_c_after']:.5g} (d0 = {r['d0']:.5g}) in "
            f"{r['dir']}{' (reused)' if r.get('reused') else ''}\n"
            f"  pressure {r['pressure_before']:.6g} -> {r['pressure_after']:.6g}  max|F| {r['fmax']:.3g}\n"
            f"  rigid rotation {r['rigid_rotation']:.3g} rad  force evaluations {r['force_evaluations']}  "
            f"wall time {r['wall_time_s']:.1f} s")
