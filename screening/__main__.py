"""``python -m screening``: the console script.

Guarded: ``python -m mpi4py.futures -m screening ...`` imports this module again on
every worker rank (as ``__worker__``), and a worker must not run the command.
"""

import sys

from screening.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
