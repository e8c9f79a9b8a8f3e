"""``screening pack``: a mechanically stable packing at a target pressure (LAMMPS)."""

from __future__ import annotations

import argparse

from screening.cli.main import finite_float
from screening.particles.lammps.input import DEFAULT_METHOD, METHODS

__all__ = ["HELP", "add_arguments", "format_text", "run"]

# Ctrl-C stops the run at its next checkpoint (exit 130); a rerun resumes
STOPS_ON_CTRL_C = True

HELP = "make a disk packing at a target pressure with LAMMPS (resumable)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--n", type=int, required=True, help="number of disks (>= 10)")
    parser.add_argument("--pressure", type=finite_float, required=True,
                        help="target virial pressure (force/length; docs/particles.md)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--out", required=True, help="output folder (resumed if it holds this run)")
    parser.add_argument("--method", default=DEFAULT_METHOD, choices=sorted(METHODS),
                        help=f"relaxation method (default {DEFAULT_METHOD})")
    parser.add_argument("--prepare", default="search", choices=["search", "compress", "pressure"],
                        help="how the target pressure is reached: search (default, staged search on the "
                             "radius scale), compress (only ever compressed), pressure (one FIRE "
                             "minimisation over positions and the radius scale; native plugin)")
    parser.add_argument("--tight-method", default=None,
                        choices=sorted(k for k, m in METHODS.items() if m.integrator == "fire"),
                        help="relax the tight stages (to --force-tol) by this FIRE method instead of --method "
                             "(a hand-over, e.g. --prepare compress --method group-native --tight-method fire: "
                             "the faster path to the research group's preparation)")
    parser.add_argument("--precondition", default="none", choices=["none", "jacobi"],
                        help="--prepare pressure only: FIRE's metric, the disks' masses (none, default) or "
                             "the Jacobi masses (each disk's diagonal contact stiffness; measured slower, "
                             "docs/particles.md)")
    parser.add_argument("--force-tol", type=finite_float, default=1e-6,
                        help="max |net contact force| per disk (default 1e-6)")
    parser.add_argument("--pressure-tol", type=finite_float, default=0.01,
                        help="relative pressure tolerance (default 0.01)")
    parser.add_argument("--r-out", type=finite_float, default=None,
                        help="wall radius (default 172*sqrt(N/80000))")
    parser.add_argument("--r-c", type=finite_float, default=None,
                        help="central-disk radius (default min(5, r_out/4))")
    parser.add_argument("--kn", type=finite_float, default=2e5, help="Hertz stiffness (default 2e5)")
    parser.add_argument("--kn-wall", type=finite_float, default=None,
                        help="wall Hertz stiffness (default kn)")
    parser.add_argument("--dt", type=finite_float, default=None,
                        help="time step override (contact-time units for fire/md)")
    parser.add_argument("--omp-threads", type=int, default=1, help="OpenMP threads (default 1)")
    parser.add_argument("--force", action="store_true", help="recompute a finished run")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")


def _quiet_if_not_mpi_root() -> bool:
    """Under ``mpiexec`` only rank 0 speaks (:func:`screening.particles.lammps.runtime.is_root`)."""
    import os
    import sys

    from screening.particles.lammps.runtime import is_root

    if not is_root():
        sys.stdout = open(os.devnull, "w")
        return True
    return False


def run(args) -> dict:
    from screening.particles.packing.driver import pack
    from screening.particles.packing.params import PackParams
    from screening.particles.relax import stderr_progress

    if _quiet_if_not_mpi_root():
        args.quiet = True
    p = PackParams(n=args.n, pressure=args.pressure, seed=args.seed, r_out=args.r_out, r_c=args.r_c,
                   kn=args.kn, kn_wall=args.kn_wall, method=args.method, force_tol=args.force_tol,
                   pressure_tol=args.pressure_tol, dt=args.dt, omp_threads=args.omp_threads,
                   prepare=args.prepare, tight_method=args.tight_method,
                   precondition=args.precondition)
    r = pack(p, args.out, force=args.force, progress=None if args.quiet else stderr_progress)
    keys = ["n", "pressure", "pressure_wall", "fmax", "phi", "z", "force_evaluations", "wall_time_s", "dir",
            "pressure_centre", "n_rattlers", "radius_scale", "r_out", "r_c", "method", "engine", "seed",
            "reused", "prepare", "tight_method", "handover_evaluations", "precondition"]
    return {k: r[k] for k in keys if k in r}


def format_text(r: dict) -> str:
    return (f"packing N={r['n']} in {r['dir']}{' (reused)' if r.get('reused') else ''}\n"
            f"  pressure {r['pressure']:.6g} (wall {r['pressure_wall']:.6g}, central disk "
            f"{r.get('pressure_centre', float('nan')):.6g})\n"
            f"  phi {r['phi']:.5f}  Z (rattlers removed) {r['z']:.4f}  rattlers {r.get('n_rattlers')}\n"
            f"  max|F| {r['fmax']:.3g}  force evaluations {r['force_evaluations']}  "
            f"wall time {r['wall_time_s']:.1f} s")
