"""The ``screening`` console script: parsing and formatting only.

``main``
    The parser (one subcommand per module under ``commands``) and the entry point.
``flags``
    Parameter names of the library's errors mapped to the flags a command prints.
"""

from screening.cli.main import main

__all__ = ["main"]
