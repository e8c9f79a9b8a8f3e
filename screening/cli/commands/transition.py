"""``screening transition``: P_c from κ against ln(1/P) of a sweep folder."""

from __future__ import annotations

__all__ = ["HELP", "add_arguments", "run", "format_text"]

HELP = "transition pressure P_c (step fit in ln 1/P, bootstrap over samples) of a sweep"


def add_arguments(parser):
    parser.add_argument("dir", metavar="DIR", help="sweep folder")
    parser.add_argument("--bootstrap", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)


def run(args) -> dict:
    from pathlib import Path

    from screening.errors import ParameterError
    from screening.pipelines.sweep.results import collect
    from screening.pipelines.transition import transition

    root = Path(args.dir)
    if not (root / "tasks").is_dir():
        raise ParameterError("DIR", f"{root} is not a sweep folder (no tasks/)")
    rows = collect(root)["rows"]
    return transition(rows, bootstrap=args.bootstrap, seed=args.seed)


def format_text(r: dict) -> str:
    if r["p_c"] is None:
        return f"no step within the sampled pressures {r['pressures']}"
    err = "" if r["kappa_anomalous_err"] is None else f" ± {r['kappa_anomalous_err']:.2g}"
    return (f"P_c = {r['p_c']:.4g}  (68 % interval [{r['p_c_low']:.4g}, {r['p_c_high']:.4g}])\n"
            f"kappa in the anomalous phase = {r['kappa_anomalous']:.4g}{err}\n({r['method']})")
