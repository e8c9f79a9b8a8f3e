"""Benchmarks, calibrations and studies of :mod:`screening`, run as modules from the
repository root (``python -m benchmarks.<folder>.<name>``); not installed with the
package.

Modules and folders
-------------------
record
    The one place that writes results: JSON and markdown side by side, atomically
    (through :mod:`screening.provenance`), with the machine and its load average.
perf
    Speed and accuracy: FEM, the FEM family against NGSolve, particles, theory, κ
    estimators, CLI start-up, warm restarts.
calibration
    Runs that produce library constants or calibration tables: the polar-quad error
    model, the κ estimator's calibration, the damped inflation's time step.
studies
    Research studies on the measured runs: the protocol experiment, the sweep report,
    signal injection.
tools
    Data tools: shipping the large runs into ``screening/data``.
results
    What they wrote (kept in git).
"""

__all__: list[str] = []
