"""Sweeps end to end, resuming, the transition estimator and the figures."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from screening.cli.main import main
from screening.errors import ParameterError
from screening.analysis.kappa import KappaOptions, estimate_kappa, read_inflation
from screening.pipelines.sweep import SweepSpec, run_sweep, task_dir
from screening.pipelines.transition import step_fit, transition

DATA = Path(__file__).parents[1] / "data" / "tiny_sweep"
TINY = dict(n=300, pressures=(20.0, 2.0), samples=1, seed=1, bootstrap=200, fe_check=False)


def strip(rows):
    return [{k: v for k, v in r.items() if k not in ("wall_time_s", "machine", "versions")} for r in rows]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "full"
    table = run_sweep(SweepSpec(**TINY), out)
    return out, table


def test_tiny_sweep_end_to_end(uninterrupted):
    out, table = uninterrupted
    rows = table["rows"]
    assert [r["pressure_target"] for r in rows] == [20.0, 2.0]
    for r in rows:
        assert abs(r["pressure"] / r["pressure_target"] - 1) < 0.011
        assert 0.75 < r["phi"] < 0.9
        # the row is the estimator's verdict on the task's own files, rattlers excluded
        task = task_dir(out, r["pressure_target"], 0)
        data = read_inflation(task)
        k = estimate_kappa(data.positions, data.displacements, r_in=data.r_in,
                           r_out=data.r_out, centre=data.centre, d0=data.d0, mask=data.mask,
                           options=KappaOptions(bootstrap=200, fe_check=False, seed=r["seed"]))
        assert (r["model"], r["kappa2"], r["kappa2_err"]) == (k.model, k.kappa2, k.kappa2_err)
        kj = json.loads((task / "kappa.json").read_text())
        assert kj["model"] == r["model"]
        assert kj["selection"]["masked_out"] == data.notes["rattlers"] > 0
    csv = (out / "results.csv").read_text().splitlines()
    assert len(csv) == 3 and csv[0].startswith("pressure_target,sample,seed")
    assert json.loads((out / "results.json").read_text())["rows"] == json.loads(
        json.dumps(rows))
    log = (task_dir(out, 2.0, 0) / "progress.log").read_text().splitlines()
    assert any("[pack" in line for line in log) and any("[inflate" in line for line in log)


def test_resume_skips_finished_tasks_and_matches_uninterrupted(uninterrupted, tmp_path):
    out = tmp_path / "resumed"
    spec = SweepSpec(**TINY)
    run_sweep(spec, out, max_tasks=1)  # "killed" after its first task
    first = task_dir(out, 20.0, 0) / "result.json"
    assert first.exists() and not (task_dir(out, 2.0, 0) / "result.json").exists()
    stamp = first.stat().st_mtime_ns
    messages = []
    table = run_sweep(spec, out, progress=messages.append)
    assert first.stat().st_mtime_ns == stamp  # not recomputed
    assert "1/2 tasks already done, 1 to run" in messages[0]
    assert strip(table["rows"]) == strip(uninterrupted[1]["rows"])


def test_folder_with_other_settings_is_refused(uninterrupted, capsys):
    out, _ = uninterrupted
    # the library names the parameter, the CLI its flag
    with pytest.raises(ParameterError, match=r"^n: .*'n': \(300, 400\).*use another --out") as exc:
        run_sweep(SweepSpec(**{**TINY, "n": 400}), out)
    assert exc.value.name == "n"
    assert main(["sweep", "--n", "400", "--pressures", "20", "2", "--seed", "1", "--no-fe",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (f"screening sweep: error: --n: {out} holds a sweep with different settings "
                   "(folder, asked): {'n': (300, 400)}; use another --out\n")


def test_transition_on_synthetic_step():
    rng = np.random.default_rng(0)
    p_true, k_a = 3.5, 0.023
    rows = []
    for p in np.geomspace(0.1, 50, 10):
        for s in range(6):
            screened = p < p_true if rng.uniform() > 0.1 else p >= p_true  # 10 % flips
            k = k_a * (1 + 0.2 * rng.standard_normal()) if screened else 0.0
            rows.append({"pressure_target": float(p), "sample": s, "kappa": k,
                         "model": "screened" if screened else "elastic"})
    t = transition(rows, bootstrap=300)
    grid = np.geomspace(0.1, 50, 10)
    below, above = grid[grid < p_true].max(), grid[grid > p_true].min()
    assert below < t["p_c"] < above
    assert t["p_c_low"] <= p_true <= t["p_c_high"] or below <= t["p_c_low"] <= above
    assert t["kappa_anomalous"] == pytest.approx(k_a, rel=0.15)
    assert t["kappa_anomalous_err"] < 0.005


def test_step_fit_exact_and_no_step():
    x = np.log(1 / np.array([50, 10, 3, 1, 0.3]))
    x_c, ka, sse = step_fit(x, [0, 0, 0, 0.02, 0.02])
    assert np.exp(-x_c) == pytest.approx(np.sqrt(3 * 1)) and ka == 0.02 and sse == 0
    t = transition([{"pressure_target": p, "model": "elastic", "kappa": 0.0}
                    for p in (50, 10, 1)])
    assert t["p_c"] is None
    assert t["kappa_anomalous"] is None and t["kappa_anomalous_err"] is None


def test_transition_and_figures_cli_on_stored_tiny_result(tmp_path, capsys):
    root = tmp_path / "tiny"
    shutil.copytree(DATA, root)
    assert main(["transition", str(root), "--json"]) == 0
    t = json.loads(capsys.readouterr().out)
    assert set(t) >= {"p_c", "p_c_low", "p_c_high", "kappa_anomalous", "kappa_anomalous_err"}
    assert main(["figures", str(root), "--json"]) == 0
    figs = json.loads(capsys.readouterr().out)["figures"]
    assert len(figs) == 10
    for f in figs:
        assert Path(f).stat().st_size > 5000
    assert {Path(f).name for f in figs} >= {"fig1_maps.png", "fig3_kappa.pdf", "fig5_sketch.png"}


def test_sweep_report_on_stored_tiny_result(tmp_path):
    from benchmarks.studies import sweep_report as mod

    root = tmp_path / "tiny"
    shutil.copytree(DATA, root)
    out = mod.report(root)
    rows = json.loads((DATA / "results.json").read_text())["rows"]
    assert [r["pressure_target"] for r in out["rows"]] == [r["pressure_target"] for r in rows]
    for got, r in zip(out["rows"], rows):
        assert got["z_zero"] == pytest.approx(r["kappa2_fit"] / r["kappa2_fit_err"])
        assert got["z_paper"] == pytest.approx((r["kappa2_fit"] - 0.023**2) / r["kappa2_fit_err"])
    md = (root / "report.md").read_text()
    assert md.count("\n| 20 |") == 1 and md.count("\n| 2 |") == 1
    assert (root / "figures" / "fig3_kappa.png").stat().st_size > 5000


@pytest.mark.parametrize("argv,needle", [
    (["sweep", "--n", "300", "--out", "x"], "--pressures/--pressure-range"),
    (["sweep", "--n", "300", "--pressures", "-1", "2", "--out", "x"], "--pressures"),
    (["sweep", "--n", "300", "--pressures", "0", "--out", "x"], "--pressures"),
    (["sweep", "--n", "5", "--pressures", "1", "--out", "x"], "--n"),
    (["sweep", "--n", "300", "--pressures", "1", "--samples", "0", "--out", "x"], "--samples"),
    (["sweep", "--n", "300", "--pressures", "1", "--bootstrap", "10", "--out", "x"],
     "--bootstrap"),
    (["sweep", "--n", "300", "--pressure-range", "5", "1", "--out", "x"], "--pressure-range"),
    (["sweep", "--n", "300", "--pressures", "1", "--workers", "0", "--out", "x"], "--workers"),
    (["sweep", "--n", "300", "--pressures", "1", "--omp-threads", "0", "--out", "x"],
     "--omp-threads"),
    (["transition", "/nonexistent"], "DIR"),
    (["figures", "/nonexistent"], "DIR"),
])
def test_bad_inputs(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(argv + ["--json"])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert code != 0 and out == "" and err.count("\n") == 1 and needle in err
    assert not (tmp_path / "x" / "tasks").exists()


def test_old_layout_folder_resumes_to_the_same_rows(uninterrupted, tmp_path):
    """A folder written before protocol/kn_wall/warm existed ran their defaults: it
    resumes (nothing to recompute) and its sweep.json gains the full system."""
    out = tmp_path / "old"
    shutil.copytree(uninterrupted[0], out)
    meta = json.loads((out / "sweep.json").read_text())
    for k in ("protocol", "kn_wall", "warm"):
        del meta["system"][k]
    (out / "sweep.json").write_text(json.dumps(meta))
    messages = []
    table = run_sweep(SweepSpec(**TINY), out, progress=messages.append)
    assert messages == ["[sweep] 2/2 tasks already done, 0 to run (each task logs its progress to "
                        f"{out / 'tasks'}/P*_s*/progress.log)"]
    assert table["rows"] == json.loads(json.dumps(uninterrupted[1]["rows"]))
    assert json.loads((out / "sweep.json").read_text())["system"] == SweepSpec(**TINY).system()


def test_stored_old_layout_folder_is_checked_setting_by_setting(tmp_path):
    from screening.pipelines.sweep.run import open_sweep

    root = tmp_path / "tiny"
    shutil.copytree(DATA, root)
    # its bootstrap of 20 is below today's minimum: the only setting a rerun differs in
    with pytest.raises(ParameterError) as exc:
        open_sweep(SweepSpec(n=300, pressures=(20.0, 2.0), seed=1, fe_check=False), root)
    assert exc.value.name == "bootstrap" and "{'bootstrap': (20, 200)}" in exc.value.message


def test_worker_processes_give_the_same_rows(uninterrupted, tmp_path):
    """The tasks pickled to local worker processes (TaskSpec) compute what one process does."""
    table = run_sweep(SweepSpec(**TINY), tmp_path / "pool", workers=2)
    assert strip(table["rows"]) == strip(uninterrupted[1]["rows"])
    assert (tmp_path / "pool" / "results.csv").read_text().splitlines()[0] == (
        uninterrupted[0] / "results.csv").read_text().splitlines()[0]
