"""The calibration benchmarks' statistics against closed forms: the coverage summary of
κ² ± err (bench_kappa_e2e) and the Hartung–Knapp normal score (bench_kappa_pooled)."""

import numpy as np
import pytest
from scipy import stats

from benchmarks.calibration import bench_kappa_e2e as e2e
from benchmarks.calibration import kappa_e2e_worlds as worlds
from benchmarks.calibration import bench_kappa_pooled as pooled


def test_coverage_of_a_right_error_is_standard_normal():
    rng = np.random.default_rng(1)
    err = rng.uniform(0.5, 2.0, 20000)
    c = e2e.coverage(err * rng.standard_normal(err.size), err)
    assert c["z_std"] == pytest.approx(1.0, abs=4 * c["z_std_se"])
    assert c["inside"] / err.size == pytest.approx(0.6827, abs=0.01)
    assert abs(c["corr_dev_err"]) < 0.03
    assert c["dev_sd"] / c["err_rms"] == pytest.approx(1.0, abs=0.03)


def test_sd_standard_error_matches_the_spread_of_sample_sds():
    rng = np.random.default_rng(2)
    errs = [rng.uniform(0.5, 2.0, 500) for _ in range(400)]
    sds = [e2e.coverage(e * rng.standard_normal(500), e) for e in errs]
    spread = np.std([c["z_std"] for c in sds], ddof=1)
    assert np.mean([c["z_std_se"] for c in sds]) == pytest.approx(spread, rel=0.15)


def test_an_error_that_moves_with_the_estimate_gives_mean_z_with_no_bias():
    # a skewed population: a rare large negative deviation comes with a large error, as
    # the real noise's outlier sector does; κ² itself is unbiased
    rng = np.random.default_rng(3)
    big = rng.random(20000) < 0.3
    dev = np.where(big, -2.0, 2.0 * 0.3 / 0.7) + 0.3 * rng.standard_normal(20000)
    err = np.where(big, 3.0, 1.0)
    c = e2e.coverage(dev, err)
    assert abs(c["dev_mean"]) < 4 * c["dev_mean_se"]
    assert c["z_mean"] > 0.3
    assert c["corr_dev_err"] < -0.8


@pytest.mark.parametrize("k", [3, 6])
def test_hk_score_is_standard_normal_for_the_exact_t_pivot(k):
    # k samples with known errors and no heterogeneity: the weighted mean over the
    # Hartung-Knapp sigma is exactly t with k - 1 degrees of freedom
    rng = np.random.default_rng(10 + k)
    m = 4000
    s = rng.uniform(0.5, 2.0, (m, k))
    y = s * rng.standard_normal((m, k))
    w = 1 / s**2
    mean = np.sum(w * y, 1) / np.sum(w, 1)
    sig_hk = np.sqrt(np.sum(w * (y - mean[:, None]) ** 2, 1) / ((k - 1) * np.sum(w, 1)))
    t1 = stats.t.ppf(stats.norm.cdf(1.0), k - 1)
    score = pooled._hk_score(mean, t1 * sig_hk, k)
    assert score["sd"] == pytest.approx(1.0, abs=4 * score["sd_se"])
    assert abs(score["mean"]) < 0.06
    inside = np.mean(np.abs(mean / (t1 * sig_hk)) <= 1)
    assert inside == pytest.approx(0.6827, abs=0.025)
    if k > 3:  # the t pivot's own sd, √((k−1)/(k−3)) / t1, exceeds 1 by construction
        assert score["pivot_sd_expected"] == pytest.approx(np.sqrt(5 / 3) / t1)
        assert np.std(mean / (t1 * sig_hk)) == pytest.approx(score["pivot_sd_expected"], rel=0.08)
    else:
        assert score["pivot_sd_expected"] == np.inf


def test_block_resample_moves_adjacent_sectors_together():
    cell = e2e.Cell("real", 45000, 0.0, 0.0, 1, block=2)
    x, d, r_in, r_out = e2e.field(cell, 7)
    th = np.arctan2(x[:, 1], x[:, 0]) % (2 * np.pi)
    target = np.minimum((th / (2 * np.pi / e2e.SECTORS)).astype(int), e2e.SECTORS - 1)
    counts = np.bincount(target, minlength=e2e.SECTORS)
    sector = e2e.world_noise("P50")[0][2]
    source = np.bincount(sector, minlength=e2e.SECTORS)
    pairs = {(source[2 * j], source[2 * j + 1]) for j in range(e2e.SECTORS // 2)}
    # every target pair of sectors is one source pair, rotated whole
    for t in range(e2e.SECTORS // 2):
        assert (counts[2 * t], counts[2 * t + 1]) in pairs


def test_source_sectors_repeat_the_circular_block_draw():
    """The sectors of the shipped run that went into a resample (the extreme-sector
    split of the report) are those the field was built from: particle counts agree."""
    cell = e2e._cb2(0.0, 1)
    x, _, _, _ = e2e.field(cell, 11)
    sector = e2e.world_noise("P50")[0][2]
    source = np.bincount(sector, minlength=e2e.SECTORS)
    drawn = e2e.source_sectors(cell, 11)
    assert drawn.sum() == e2e.SECTORS
    assert len(x) == int(drawn @ source)
    assert not np.array_equal(drawn, e2e.source_sectors(cell, 12))


def test_extreme_split_finds_the_sector_that_moves_the_estimate():
    """Rows whose deviation is set by one source sector's draw count: the split names
    that sector and puts the resamples without it above, those with it below."""
    cell = e2e._cb2(0.0, 1)
    rows = []
    for seed in range(200):
        c = e2e.source_sectors(cell, seed)
        dev = 1.0 - 3.0 * c[5] + 0.01 * (seed % 7)
        rows.append({"seed": seed, "seed_used": seed, "kappa2_true": 0.0}
                    | {k: dev for k in ("kappa2", "fit_kappa2", "dipole_kappa2")}
                    | {f"{k}_err": 1.0 for k in ("kappa2", "fit_kappa2", "dipole_kappa2")})
    x = e2e.extreme_split(cell, rows)
    assert x["sector"] == 5 and x["influence_sd"] < -5
    assert x["combined_without"]["z_mean"] > 0.9 and x["combined_with"]["z_mean"] < -1.5


def test_a_pooled_world_draws_its_blocks_from_every_run_and_the_split_names_the_run():
    """A world of several measured runs: the resample's particles are those of the source
    sectors that :func:`source_sectors` names (run-major), every run of the pool is drawn
    from, and the extreme-sector split names a sector of the right run."""
    from benchmarks.calibration import elastic_runs

    cell = e2e.Cell("real", 20000, 0.0, 0.0, 1, "pool20k", block=2, circular=True)
    runs = e2e.world_noise("pool20k")
    assert len(runs) == len(elastic_runs.POOLS["pool20k"]) >= 3
    sizes = np.concatenate([np.bincount(sector, minlength=e2e.SECTORS) for _, _, sector, _, _ in runs])
    k = len(runs)
    drawn = np.array([e2e.source_sectors(cell, s, k) for s in range(60)])
    assert (drawn.sum(1) == e2e.SECTORS).all()
    assert (drawn.reshape(60, k, e2e.SECTORS).sum((0, 2)) > 0).all()  # every run contributes
    for s in (3, 4):
        x, d, r_in, r_out = e2e.field(cell, s)
        assert len(x) == int(drawn[s] @ sizes) and (r_in, r_out) == (runs[0][3], runs[0][4])
    rows = []
    for s in range(400):
        dev = 1.0 - 3.0 * e2e.source_sectors(cell, s, k)[e2e.SECTORS + 7] + 0.01 * (s % 7)
        rows.append({"seed": s, "seed_used": s, "kappa2_true": 0.0}
                    | {m: dev for m in ("kappa2", "fit_kappa2", "dipole_kappa2")}
                    | {f"{m}_err": 1.0 for m in ("kappa2", "fit_kappa2", "dipole_kappa2")})
    assert e2e.extreme_split(cell, rows, k)["sector"] == e2e.SECTORS + 7  # run 1, sector 7


def test_a_one_run_world_draws_as_before_pools_were_added():
    """The pooled draw reduces to the one-run draw: seed 11 of the round-4 cell takes the
    sectors it always took (the committed raw rows stay reproducible)."""
    cell = e2e._cb2(0.0, 1)
    src = np.random.default_rng(11).integers(0, e2e.SECTORS, e2e.SECTORS // 2)
    want = np.zeros(e2e.SECTORS, int)
    for j in src:
        want[(j + np.arange(2)) % e2e.SECTORS] += 1
    assert np.array_equal(e2e.source_sectors(cell, 11), want)


def test_exporting_a_run_that_is_not_the_committed_one_is_refused(tmp_path):
    import json

    from benchmarks.calibration import elastic_runs

    folder = tmp_path / elastic_runs.POOLS["pool20k"][0]
    folder.mkdir()
    rec = json.loads((elastic_runs.RUNS / f"{folder.name}.json").read_text())
    (folder / "kappa.json").write_text(json.dumps({"fit": {"kappa2": rec["row"]["kappa2_fit"] + 1e-9},
                                                   "dipole": {"kappa2": rec["row"]["kappa2_dipole"]}}))
    with pytest.raises(ValueError, match="kappa2_fit"):
        elastic_runs.export(folder)


def test_the_independent_runs_world_keeps_each_runs_own_deviation(tmp_path, monkeypatch):
    """The ensemble world (tiny runs here): each run's noise is its displacement less the
    mean profile of the *other* runs (so its own ring-mean deviation stays), the world's
    field is the exact one plus that noise, and a second ``make_ensemble`` redoes nothing."""
    from benchmarks.calibration import elastic_runs as er
    from screening.particles.packing.params import PackParams

    monkeypatch.setitem(er.ENSEMBLES, "p0.4", PackParams(n=150, pressure=2.0))
    monkeypatch.setattr(er, "ENSEMBLE_WORK", tmp_path)
    lines = []
    er.make_ensemble(range(1, 4), "p0.4", progress=lines.append)
    er.make_ensemble(range(1, 4), "p0.4", progress=lines.append)
    assert len(lines) == 3
    er.ensemble_noise.cache_clear()
    runs = er.ensemble_noise(4, bins=6)
    p = er.ENSEMBLES["p0.4"].resolved()
    edges = np.linspace(p.r_c, p.r_out, 7)
    mid = 0.5 * (edges[1:] + edges[:-1])
    # the other runs' particles pooled directly: their mean u_r per bin
    data = [er._run_profile(er.ensemble_folder(s), edges)[:2] for s in (1, 2, 3)]
    xo = np.concatenate([data[1][0], data[2][0]])
    do = np.concatenate([data[1][1], data[2][1]])
    ro = np.hypot(*xo.T)
    uro = np.sum(do * xo / ro[:, None], 1)
    k = np.clip(np.digitize(ro, edges) - 1, 0, 5)
    mean_r = np.bincount(k, uro, 6) / np.bincount(k, None, 6)
    x0, d0 = data[0]
    r0 = np.hypot(*x0.T)
    ur_noise = np.sum(runs[0][1] * x0 / r0[:, None], 1)
    assert np.allclose(np.sum(d0 * x0 / r0[:, None], 1) - ur_noise, np.interp(r0, mid, mean_r))
    monkeypatch.setattr(worlds, "ensemble_noise", lambda stop, ensemble: runs)
    cell = e2e.Cell("runs", 150, 0.0, 0.0, 3)
    x, d, r_in, r_out = e2e.field(cell, 0, 1)
    r = np.hypot(*x.T)
    assert np.allclose(d - runs[1][1], worlds.exact_displacement(r_in, r_out, 0.0, r)[:, None] * x / r[:, None])
    er.ensemble_noise.cache_clear()
