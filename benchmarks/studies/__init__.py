"""Research studies on measured runs (``python -m benchmarks.studies.<name>``).

Modules
-------
protocols
    The protocol experiment: do the inflation protocols change the verdict?
protocol_tables
    Its report's tables and profile figure, from the run records.
protocol_inflight
    Its damped runs in flight: checkpoints analysed as they are and after FIRE to rest.
sweep_report
    Report of a measured sweep: the table, P_c, the figures, costs, and the paper.
bench_injection
    Signal injection into the measured N = 45 000 runs.
"""

__all__: list[str] = []
