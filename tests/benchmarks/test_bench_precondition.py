"""The preconditioner / threads benchmark: its rows, ratios and report on small runs."""

import numpy as np
import pytest

from benchmarks.perf import bench_precondition as bp


def test_thread_rows_and_ratios(tmp_path, monkeypatch):
    monkeypatch.setattr(bp, "WORK", tmp_path)
    monkeypatch.setattr(bp, "BLOCK", 20)
    bp.measure_threads([300], [1, 2], reps=1)
    rows = bp._rows("threads")
    assert [r["threads"] for r in rows] == [1, 2]
    assert all(r["force_evaluations"] >= 20 and r["ms_per_evaluation"] > 0 for r in rows)
    lines, stats = bp._threads_lines(rows)
    assert len(stats) == 2 and all(k.endswith(("/300/1", "/300/2")) for k in stats)


def test_jacobi_ratios_pair_the_seeds():
    rows = [{"n": 100, "target_pressure": 1.0, "seed": s, "precondition": pc, "force_evaluations": e,
             "wall_time_s": w, "pressure": 1.0, "fmax": 1e-7, "phi": 0.84, "loadavg_before": [1, 1, 1],
             "loadavg_after": [1, 1, 1]}
            for s, pc, e, w in [(1, "none", 100, 1.0), (1, "jacobi", 200, 4.0), (2, "none", 400, 2.0),
                                (2, "jacobi", 200, 1.0), (3, "none", 100, 1.0), (3, "jacobi", 150, 1.0)]]
    _, ratios = bp._jacobi_lines(rows)
    d = ratios["100/1"]
    assert d["evaluations_ratio"] == [2.0, 0.5, 1.5] and d["wall_ratio"] == [4.0, 0.5, 1.0]
    assert d["geometric_mean_evaluations_ratio"] == pytest.approx(1.5 ** (1 / 3))
    assert ratios["all"]["pairs"] == 3 and ratios["all"]["jacobi_fewer"] == 1


def test_jacobi_masses_are_the_floored_diagonal_stiffness():
    """Two disks in contact and one touching nothing: each contact's curvature on both
    disks, the loose disk at the floor (a fraction of the median)."""
    from screening.particles.container import Container
    from screening.particles.hessian import contact_geometry

    box = Container(20.0, 1.0, 2e5, 2e5)
    x = np.array([[5.0, 0.0], [5.95, 0.0], [-5.0, 0.0]])
    r = np.array([0.5, 0.5, 0.5])
    g = contact_geometry(x, r, box)
    m = bp._jacobi_masses(g, 3, 0.1)
    k = 1.5 * 2e5 * np.sqrt(0.25 * 0.05)
    assert m[0] == pytest.approx(k) and m[1] == pytest.approx(k) and m[2] == pytest.approx(0.1 * k)
