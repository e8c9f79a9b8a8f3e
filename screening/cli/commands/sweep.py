"""``screening sweep``: pack, inflate and κ for every (pressure, sample), resumable."""

from __future__ import annotations

import sys

from screening.cli.flags import as_flags
from screening.cli.main import finite_float
from screening.errors import ParameterError

__all__ = ["HELP", "FLAGS", "add_arguments", "spec_from_args", "run", "format_text"]

# Ctrl-C stops the run at its next checkpoint (exit 130); a rerun resumes
STOPS_ON_CTRL_C = True

HELP = "pressure sweep: pack + inflate + kappa per (P, sample) in parallel, resumable"

# the flag of each parameter of SweepSpec, pressure_range and open_sweep; ``fe_check``
# (set by --no-fe) keeps the name the folder-mismatch message has always printed
FLAGS = {name: "--" + name.replace("_", "-") for name in (
    "n", "pressures", "samples", "seed", "method", "force_tol", "by", "bootstrap", "fe_check",
    "protocol", "kn_wall", "warm", "count", "workers", "omp_threads", "executor", "scheduler",
    "allow_mixed_engines", "worker_dir")}
FLAGS.update({"lo": "--pressure-range LO", "hi": "--pressure-range HI", "lo/hi": "--pressure-range"})


def add_arguments(parser):
    from screening.particles.inflation.protocols import DEFAULT_PROTOCOL, PROTOCOLS
    from screening.pipelines.sweep.executor import KINDS

    parser.add_argument("--n", type=int, required=True, help="disks per packing (>= 10)")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--pressures", type=finite_float, nargs="+", metavar="P")
    g.add_argument("--pressure-range", type=finite_float, nargs=2, metavar=("LO", "HI"),
                   help="log-spaced pressures from LO to HI (with --count)")
    parser.add_argument("--count", type=int, default=8, help="pressures in --pressure-range")
    parser.add_argument("--samples", type=int, default=1, help="samples per pressure")
    parser.add_argument("--seed", type=int, default=0, help="seed of sample 0 (sample s: seed+s)")
    parser.add_argument("--out", required=True, help="sweep folder (resumed when rerun)")
    parser.add_argument("--workers", type=int, default=None,
                        help="tasks in flight at once (default: 1 local or a new Dask cluster; "
                             "every worker of an MPI pool or a running Dask scheduler)")
    parser.add_argument("--omp-threads", type=int, default=1,
                        help="LAMMPS OpenMP threads per worker (default 1: on shared cores "
                             "OpenMP threads spin-wait and run many times slower; use "
                             "--workers or mpiexec to use more cores)")
    parser.add_argument("--executor", choices=KINDS, default="local")
    parser.add_argument("--scheduler", help="Dask scheduler address (with --executor dask)")
    parser.add_argument("--worker-dir", default=None,
                        help="workers without the client's filesystem compute in DIR/<sweep id> on "
                             "their own disk; the small result files travel back to --out")
    parser.add_argument("--method", default=None, help="relaxation method (see 'pack')")
    parser.add_argument("--force-tol", type=finite_float, default=1e-6)
    parser.add_argument("--by", type=finite_float, default=0.25, help="relative inflation")
    parser.add_argument("--protocol", default=DEFAULT_PROTOCOL, choices=PROTOCOLS,
                        help=f"inflation protocol (see 'inflate'; default {DEFAULT_PROTOCOL})")
    parser.add_argument("--kn-wall", type=finite_float, default=None,
                        help="wall Hertz stiffness (default kn)")
    parser.add_argument("--warm", action="store_true",
                        help="prepare each sample's pressures along one decompression history (each "
                             "packing starts from the sample's packing at the next higher pressure)")
    parser.add_argument("--bootstrap", type=int, default=200, help="kappa bootstrap replicates")
    parser.add_argument("--no-fe", action="store_true", help="skip the FE cross-check")
    parser.add_argument("--allow-mixed-engines", action="store_true",
                        help="accept tasks that ran on another LAMMPS engine than the sweep's (a "
                             "worker without a C++ compiler runs gran/hertz/history: other packings)")
    parser.add_argument("--reanalyse", action="store_true",
                        help="only recompute kappa of the done tasks (after an estimator change)")


def spec_from_args(args):
    from screening.pipelines.sweep.spec import SweepSpec, pressure_range

    if args.pressures is None and args.pressure_range is None:
        raise ParameterError("--pressures/--pressure-range", "give --pressures P1 P2 ... or "
                                                             "--pressure-range LO HI --count K")
    pressures = (tuple(args.pressures) if args.pressures is not None
                 else pressure_range(*args.pressure_range, args.count))
    return SweepSpec(n=args.n, pressures=pressures, samples=args.samples, seed=args.seed,
                     method=args.method, force_tol=args.force_tol, by=args.by, protocol=args.protocol,
                     kn_wall=args.kn_wall, warm=args.warm,
                     bootstrap=args.bootstrap, fe_check=not args.no_fe)


def run(args) -> dict:
    from screening.pipelines.sweep.run import open_sweep, reanalyse

    say = lambda m: (sys.stderr.write(m + "\n"), sys.stderr.flush())  # noqa: E731
    if args.reanalyse:
        table = reanalyse(args.out, progress=say)
        return {"dir": args.out, "tasks": len(table["rows"]), "rows": table["rows"]}
    # errors about the arguments name their flags; a task's own (its packing's
    # method, an inflation short of force_tol) keep their parameter's name
    with as_flags(FLAGS):
        sweep = open_sweep(spec_from_args(args), args.out, workers=args.workers,
                           executor=args.executor, scheduler=args.scheduler,
                           omp_threads=args.omp_threads, progress=say,
                           allow_mixed_engines=args.allow_mixed_engines, worker_dir=args.worker_dir)
    # a task's engine, a worker that does not see --out
    with as_flags({k: FLAGS[k] for k in ("allow_mixed_engines", "worker_dir")}):
        table = sweep.run()
    return {"dir": args.out, "tasks": len(table["rows"]), "rows": table["rows"]}


def format_text(res: dict) -> str:
    lines = [f"{res['tasks']} tasks in {res['dir']} (results.csv, results.json)",
             f"{'P':>10} {'sample':>6} {'model':>18} {'kappa':>10} {'P virial':>10} {'phi':>7}"]
    for r in res["rows"]:
        k = "-" if r["kappa"] is None else f"{r['kappa']:.4g}"
        lines.append(f"{r['pressure_target']:10.4g} {r['sample']:6d} {r['model']:>18} {k:>10} "
                     f"{r['pressure']:10.4g} {r['phi']:7.4f}")
    return "\n".join(lines)
