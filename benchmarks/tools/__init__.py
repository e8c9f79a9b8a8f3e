"""Data tools (``python -m benchmarks.tools.<name>``).

Modules
-------
ship_large_runs
    Copy a sweep's end tasks and results table into ``screening/data`` for the demo.
"""

__all__: list[str] = []
