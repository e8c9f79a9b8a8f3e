"""Calibrations: runs whose results are library constants or calibration tables
(``python -m benchmarks.calibration.<name>``).

Modules
-------
calibrate_polar
    The a priori error and cost model of fem2d Q_p on the polar quadrilaterals.
bench_kappa_calibration
    Calibration of the κ estimator's tests on synthetic data.
bench_damped_dt
    The damped inflation's time step: dt against dt/2 on several samples.
bench_kappa_e2e
    End-to-end calibration of the κ rule on particle data (worlds in
    ``kappa_e2e_worlds``, measured runs and the independent-runs ensemble in
    ``elastic_runs``).
"""

__all__: list[str] = []
