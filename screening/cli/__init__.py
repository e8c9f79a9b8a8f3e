"""The ``screening`` console script: parsing and formatting only (``main``), one module
per subcommand under ``commands``."""

from screening.cli.main import main

__all__ = ["main"]
