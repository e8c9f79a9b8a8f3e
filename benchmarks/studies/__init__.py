"""Research studies on measured runs (``python -m benchmarks.studies.<name>``).

Modules
-------
protocols
    The protocol experiment: do the inflation protocols change the verdict?
sweep_report
    Report of a measured sweep: the table, P_c, the figures, costs, and the paper.
bench_injection
    Signal injection into the measured N = 45 000 runs.
"""

__all__: list[str] = []
