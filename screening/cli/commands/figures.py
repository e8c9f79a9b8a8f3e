"""``screening figures``: the paper's Fig. 1-5 from a sweep folder."""

from __future__ import annotations

__all__ = ["HELP", "add_arguments", "run", "format_text"]

HELP = "write the paper's five figures (PNG and PDF) from a sweep folder"


def add_arguments(parser):
    parser.add_argument("dir", metavar="DIR", help="sweep folder")
    parser.add_argument("--out", help="figure folder (default DIR/figures)")


def run(args) -> dict:
    from pathlib import Path

    from screening.errors import ParameterError
    from screening.pipelines.figures import sweep_figures
    from screening.pipelines.sweep.results import collect

    root = Path(args.dir)
    if not (root / "tasks").is_dir():
        raise ParameterError("DIR", f"{root} is not a sweep folder (no tasks/)")
    collect(root)
    return {"figures": [str(p) for p in sweep_figures(root, args.out)]}


def format_text(r: dict) -> str:
    return "\n".join(r["figures"])
