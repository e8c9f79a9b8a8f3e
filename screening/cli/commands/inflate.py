"""``screening inflate``: inflate the central disk of a packing, record displacements."""

from __future__ import annotations

import argparse

from screening.cli.main import finite_float
from screening.particles.inflation.protocols import DEFAULT_PROTOCOL, PROTOCOLS
from screening.particles.lammps.input import DAMPED_DT

__all__ = ["HELP", "add_arguments", "format_text", "run"]

# Ctrl-C stops the run at its next checkpoint (exit 130); a rerun resumes
STOPS_ON_CTRL_C = True

HELP = "inflate the central disk of a packing made by 'screening pack'"
FLAGS = {"by": "--by", "growth": "--growth", "protocol": "--protocol", "stages": "--stages",
         "force_tol": "--force-tol", "kn_wall": "--kn-wall", "dt": "--dt", "handover": "--handover",
         "finish": "--finish"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", metavar="DIR", help="folder of a finished 'screening pack' run")
    parser.add_argument("--by", type=finite_float, default=None,
                        help="relative growth of the central-disk radius (default 0.25)")
    parser.add_argument("--growth", default="central", choices=("central", "distributed"),
                        help="what grows (default central): the central disk by --by, or every disk "
                             "by the research group's distributed profile g(r) (one step; docs/particles.md)")
    parser.add_argument("--protocol", default=DEFAULT_PROTOCOL, choices=PROTOCOLS,
                        help=f"how the inflated state is reached (default {DEFAULT_PROTOCOL}): staged-fire = "
                             "--stages FIRE steps, step-fire = one step + FIRE, step-damped = one step + "
                             "the research group's damped dynamics")
    parser.add_argument("--stages", type=int, default=None,
                        help="equal radius steps of staged-fire (default 5; the step protocols: 1)")
    parser.add_argument("--kn-wall", type=finite_float, default=None,
                        help="wall Hertz stiffness during the inflation (default: the packing's; "
                             "another value re-relaxes the packing in that wall first)")
    parser.add_argument("--dt", type=finite_float, default=None,
                        help=f"time step of step-damped (default {DAMPED_DT:g})")
    parser.add_argument("--handover", type=finite_float, default=None,
                        help="step-damped: finish with FIRE once max|F| and sqrt(KE per disk) are below "
                             "HANDOVER * P * mean diameter (default 0.01; 0: damped to the end)")
    parser.add_argument("--finish", default="fire", choices=("fire", "newton"),
                        help="how step-fire's relaxation ends (default fire): fire = FIRE to the tolerance, "
                             "newton = FIRE to max|F| 1e-3, then Newton's method (serial only)")
    parser.add_argument("--force-tol", type=finite_float, default=None,
                        help="force tolerance (default: the packing's)")
    parser.add_argument("--force", action="store_true", help="recompute a finished inflation")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")


def run(args) -> dict:
    from screening.cli.commands.pack import _quiet_if_not_mpi_root

    if _quiet_if_not_mpi_root():
        args.quiet = True
    from screening.particles.inflation.driver import inflate
    from screening.particles.inflation.params import InflateParams
    from screening.particles.relax import stderr_progress

    from screening.cli.flags import as_flags

    ip = InflateParams(by=args.by, protocol=args.protocol, stages=args.stages, force_tol=args.force_tol,
                       kn_wall=args.kn_wall, dt=args.dt, handover=args.handover, growth=args.growth,
                       finish=args.finish)
    with as_flags(FLAGS):  # the parameters the user typed, checked before any work
        ip.validated()
    r = inflate(args.dir, ip, force=args.force, progress=None if args.quiet else stderr_progress)
    keys = ["protocol", "finish", "growth", "d0", "pressure_after", "kn_wall", "damped_steps", "handover_at", "fmax",
            "force_evaluations", "evaluations_equivalent", "wall_time_s", "pressure_before", "pressure_wall_after",
            "pressure_centre_after", "r_c", "r_c_after", "rigid_rotation", "dir", "reused"]
    return {k: r[k] for k in keys if k in r}


def format_text(r: dict) -> str:
    what = (f"rescaled every disk by the distributed profile (central disk r_c {r['r_c']:.5g} fixed"
            if r.get("growth") == "distributed" else
            f"inflated central disk r_c {r['r_c']:.5g} -> {r['r_c_after']:.5g} (d0 = {r['d0']:.5g}")
    return (f"{what}, {r.get('protocol', DEFAULT_PROTOCOL)}) in "
            f"{r['dir']}{' (reused)' if r.get('reused') else ''}\n"
            f"  pressure {r['pressure_before']:.6g} -> {r['pressure_after']:.6g}  max|F| {r['fmax']:.3g}\n"
            f"  rigid rotation {r['rigid_rotation']:.3g} rad  force evaluations {r['force_evaluations']}  "
            f"wall time {r['wall_time_s']:.1f} s")
