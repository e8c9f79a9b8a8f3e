"""Subcommands of the ``screening`` console script, one module each (see ``screening.cli.main``)."""
