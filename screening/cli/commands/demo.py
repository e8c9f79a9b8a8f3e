"""``screening demo``: the main job (see :mod:`screening.pipelines.demo`)."""

from __future__ import annotations

import sys

from screening.cli.flags import as_flags
from screening.cli.main import finite_float

__all__ = ["HELP", "FLAGS", "add_arguments", "run", "format_text"]

HELP = ("main job: live small system end to end + shipped large run + measured sweep "
        "-> five figures and a summary")

# the parameters of the live sweep's spec that this command sets
FLAGS = {"n": "--n", "pressures": "--pressures", "bootstrap": "--bootstrap"}


def add_arguments(parser):
    parser.add_argument("--out", default="demo-output", help="output folder (default demo-output)")
    parser.add_argument("--n", type=int, default=2000, help="disks of the live system")
    parser.add_argument("--pressures", type=finite_float, nargs="+", default=[20.0, 1.0],
                        help="pressures of the live system")
    parser.add_argument("--bootstrap", type=int, default=200)


def run(args) -> dict:
    from screening.pipelines.demo import demo

    with as_flags(FLAGS):
        return demo(args.out, n_live=args.n, live_pressures=tuple(args.pressures),
                    bootstrap=args.bootstrap,
                    progress=lambda m: (sys.stderr.write(m + "\n"), sys.stderr.flush()))


def format_text(s: dict) -> str:
    from screening.pipelines.demo import summary_text

    return summary_text(s)
