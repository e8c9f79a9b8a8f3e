"""The ``screening`` console script.

Each subcommand lives in ``screening/cli/commands/<name>.py`` and is discovered at start-up.
A command module defines

``HELP``
    one-line description;
``add_arguments(parser)``
    its options (``--json`` is added here, for every command);
``run(args) -> dict``
    the work, returning a JSON-able dict;
``format_text(result) -> str``
    the readable output used without ``--json``;
``STOPS_ON_CTRL_C`` (optional, True)
    its runs stop at their next checkpoint on Ctrl-C (exit status 130).

With ``--json`` a command prints exactly one JSON object on stdout and nothing else.
A result whose ``tol_met`` is False is still printed, then one line on stderr says
why, exit status 3.  Errors exit non-zero with one line on stderr naming the parameter (by its flag,
:mod:`screening.cli.flags`) and what is allowed.
"""

from __future__ import annotations

import argparse
import importlib
import math
import pkgutil
import sys

from screening.cli import commands
from screening.cli.flags import error_text
from screening.errors import ParameterError
from screening.particles.stop import Stopped
from screening.provenance import to_json

__all__ = ["main", "build_parser", "finite_float"]


class _OneLineParser(argparse.ArgumentParser):
    """argparse parser whose errors are a single line on stderr, exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        sys.stderr.write(f"screening {self.prog.split(' ', 1)[-1]}: error: {message}\n"
                         if " " in self.prog else f"screening: error: {message}\n")
        sys.exit(2)


def finite_float(text: str) -> float:
    """argparse type: a finite float (``nan``/``inf`` are rejected)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a finite real number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite real number, got {text!r}")
    return value


def _command_modules(only=None):
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda i: i.name):
        if not info.name.startswith("_") and only in (None, info.name):
            yield info.name, importlib.import_module(f"{commands.__name__}.{info.name}")


def _requested_command(argv):
    """The module name of the subcommand ``argv`` starts with, if it names one: only
    that module is imported (a fresh ``screening solve`` need not import the others)."""
    if not argv or argv[0].startswith("-"):
        return None
    name = argv[0].replace("-", "_")
    names = {i.name for i in pkgutil.iter_modules(commands.__path__)}
    return name if name in names and not name.startswith("_") else None


def build_parser(argv=None) -> argparse.ArgumentParser:
    """The argument parser with every discovered subcommand (only the one ``argv``
    names, when it names one)."""
    parser = _OneLineParser(prog="screening", description=__doc__.splitlines()[0])
    from screening import __version__

    parser.add_argument("--version", action="version", version=f"screening {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)
    sub.required = True
    for name, module in _command_modules(_requested_command(argv)):
        p = sub.add_parser(name.replace("_", "-"), help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        p.set_defaults(_module=module)
    return parser


def _run(module, args) -> dict:
    """``module.run(args)``; a command that declares ``STOPS_ON_CTRL_C`` (its runs have
    safe points, :mod:`screening.particles.stop`) runs with Ctrl-C asking for a stop."""
    if not getattr(module, "STOPS_ON_CTRL_C", False):
        return module.run(args)
    from screening.particles.lammps.runtime import is_root
    from screening.particles.stop import stop_on_sigint

    say = (lambda m: (sys.stderr.write(m + "\n"), sys.stderr.flush())) if is_root() else None  # noqa: E731
    with stop_on_sigint(say):
        return module.run(args)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    module = args._module
    try:
        result = _run(module, args)
    except ParameterError as exc:
        sys.stderr.write(f"screening {args.command}: error: {error_text(exc)}\n")
        return 2
    except Stopped as exc:  # Ctrl-C honoured at a checkpoint
        sys.stderr.write(f"screening {args.command}: interrupted: {exc}\n")
        return 130
    if args.json:
        sys.stdout.write(to_json(result) + "\n")
    else:
        sys.stdout.write(module.format_text(result).rstrip("\n") + "\n")
    if isinstance(result, dict) and result.get("tol_met") is False:
        # the best field was written above; say why it misses tol, in one line
        why = result.get("refusal") or (f"error estimate {result['error_estimate']:.3g} > "
                                         f"tol {result['tol']:.3g}")
        sys.stderr.write(f"screening {args.command}: tol not met: {why}\n")
        return 3
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
