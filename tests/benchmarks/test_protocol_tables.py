"""benchmarks.studies.protocol_tables: the protocol report's tables, from records alone."""

import pytest

from benchmarks.studies import protocol_tables as T

ROW = {"model": "elastic", "kappa2_fit": 1e-4, "kappa2_fit_err": 2e-5, "kappa2_dipole": -3e-5,
       "kappa2_dipole_err": 4e-5, "chi2_dof_elastic": 1.5, "r_p_two_zone": 40.0, "r_p_two_zone_err": 9.0,
       "p_two_zone": 0.3}


def _run(seed, key, **kw):
    return {"seed": seed, "key": key, "protocol": "step-fire", "inflation_parameters": {"dt": None},
            "kn_wall_factor": 1, "by": 0.25, "row": ROW, "pressure_before": 0.4, "pressure_after": 2.5,
            "rattlers_after": 0.05, "inflation_wall_s": 12.0, "inflation_evaluations": 345, **kw}


def test_run_table_one_line_per_run_by_seed():
    lines = T.run_table([_run(2, "b"), _run(1, "a", rattlers_excluded=False)])
    assert lines[1] == "|" + "---|" * 20 and len(lines) == 4
    assert lines[2].startswith("| 1 | step-fire | - | 1 | 0.25 | elastic | 0.0001 ± 2e-05 | -3e-05 ± 4e-05 | "
                               "1.5 |")
    assert "5.0% (kept)" in lines[2] and "| 40 ± 9 (p 0.3) |" in lines[2]
    assert lines[3].startswith("| 2 |") and "(kept)" not in lines[3]


def test_packing_and_inflight_tables_are_empty_without_data():
    assert T.packing_lines({}) == []
    assert T.inflight_lines([], {}) == []
    assert T.inflight_lines([{"key": "k"}], {"k": [{}]}) == []  # finished: not in flight


def test_packing_lines():
    rec = {"pack_n20_p1_s1": {"n": 20, "pressure": 1.0, "phi": 0.84, "z": 4.1, "force_evaluations": 9,
                              "wall_time_s": 3.2, "loadavg": [1.5, 1, 1]}}
    lines = T.packing_lines(rec)
    assert lines[0] == "## Packings" and lines[-1] == ""
    assert "| pack_n20_p1_s1 | 1 | 0.8400 | 4.100 | 9 | 3 | 1.5 |" in lines


def test_inflight_lines_list_the_course_of_an_unfinished_run():
    entry = {"pressure_before": 0.4, "step": 1000, "pressure": 0.01, "fmax": 1e-3, "ke": 1e-9,
             "rattlers": 0.1,
             "wall_time_s": 60.0}
    lines = T.inflight_lines([], {"run": [entry]})
    assert "| run | 0.4 | 1000 | 0.01 | 0.001 | 1e-09 | 10.0% | 60 |" in lines
    assert "### The fields of the unfinished damped runs" not in lines


def test_damped_lines_need_a_snapshot():
    assert T.damped_lines([], lambda n, seed: {}) == []
    fire = {**_run(1, "n20_fire"), "n": 20, "pressure_target": 0.4, "r_in": 5.0, "r_out": 20.0}
    assert T.damped_lines([fire], lambda n, seed: {}) == []


def test_seed_pools_replace_the_plain_means_and_keep_them_beside():
    rows = [dict(ROW, kappa2_fit=k, kappa2_fit_err=e) for k, e in ((1e-4, 1e-5), (3e-4, 1e-5))]
    value, err, text = T._mean(rows)
    assert value == 2e-4  # equal errors: the mean; the seeds disagree (Q = 200): err > the plain one
    assert err > 5e-5 and "(mean 0.0002 ± 7.1e-06)" in text
    assert T._mean([ROW, ROW])[2] == "0.0001 ± 1.4e-05"  # they agree: one number


def test_protocol_pooled_residual_is_zero_for_an_exact_eq1_profile():
    from benchmarks.studies import protocol_pooled as P
    from screening.analysis import coarse
    from screening.analysis.kappa.models import Bins
    from screening.continuum.theory import radial_displacement

    edges = coarse.bin_edges(7.5, 170.0, bins=30)
    b = Bins(edges)
    r = b.of(lambda x: x)
    d = 1.25 * b.of(lambda x: radial_displacement(x, 5.5, 171.45, 1.0, 0.0))
    rec = {"profile": {"r": r, "d_r": d, "d_r_err": 0.01 + 0 * r}, "r_in": 5.5, "r_out": 171.45, "d0": 1.25}
    assert abs(P.residual(rec)) < 2e-5
    rec["profile"]["d_r"] = d + 0.01
    assert P.residual(rec) > 1e-3
    assert P.fisher([0.5]) == pytest.approx(0.5) and P.fisher([]) is None
