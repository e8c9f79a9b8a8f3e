"""The recompressed-state table: one row per state, its run key, and the mean change of
κ² kept apart for each inflation amplitude."""

from benchmarks.studies.protocol_recompress import recompressed_lines


def _state(run, fit_rest, fit_new):
    row = lambda v: {"model": "elastic", "kappa2_fit": v, "kappa2_fit_err": 1e-4,  # noqa: E731
                     "kappa2_dipole": v, "kappa2_dipole_err": 1e-4}
    return {"run": run, "n": 20000, "seed": 1, "pressure_at_rest": 1e-3, "pressure": 0.4,
            "radius_factor": 1.0003, "row_at_rest": row(fit_rest), "row": row(fit_new),
            "force_evaluations": 1000}


def test_means_are_per_amplitude():
    done = {"a_by0.05": _state("n20000_p0.4_s5_step-damped_kw1_by0.05", 1e-4, 3e-4),
            "b_by0.05": _state("n20000_p0.4_s6_step-damped_kw1_by0.05", 2e-4, 2e-4),
            "c@rest9": _state("n20000_p0.4_s9_step-damped_kw1_by0.25", 5e-4, 1e-4),
            "d": _state("n20000_p0.4_s5_step-damped_kw1_by0.25_group-fast", 1e-4, 3e-4)}
    lines = recompressed_lines(done)
    assert sum("n20000_p0.4_s" in line for line in lines) == 4
    mean = lines[-2]
    assert "1.00e-04 over 2 state(s) at by = 0.05" in mean
    # a preparation after the amplitude in the key is the same amplitude
    assert "-1.00e-04 over 2 state(s) at by = 0.25" in mean and "group" not in mean


def test_nothing_recompressed_gives_no_section():
    assert recompressed_lines({}) == []
