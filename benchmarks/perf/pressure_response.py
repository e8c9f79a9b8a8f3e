"""The inflation response of the two preparations (``search``, ``pressure``), seed by seed,
and the two-sample tests between them (``bench_pressure response``).

Per (N, P, seed, preparation): the packing, then the one-step 25 % inflation
(``InflateParams(protocol="step-fire")``: the central disk grown by 25 % in one step,
relaxed by FIRE to the packing's tolerance), then
:func:`screening.analysis.kappa.estimate_kappa` on it.  Every pressure's samples share
one analysed range (:func:`options_for`), so that the fit bins, and with them the d_r
profiles, are the same for every seed and both preparations.  Packings and inflations
stay in the work folder (a rerun reuses them); a row is appended to a JSON-lines file
after each sample.

What each row carries: φ, Z and the rattler fraction of the packing, the pressure after
the inflation, the binned ⟨d_r⟩(r) of the estimator (rotation removed, as it removes
it), the non-affine rms displacement (the displacement less the binned axisymmetric
field ⟨d_r⟩ e_r + ⟨d_θ⟩ e_θ, over the analysed non-rattlers), and κ² by the fit and by
the dipoles with their bootstrap errors.
"""

from __future__ import annotations

import json
import time

import numpy as np

from benchmarks import record
from benchmarks.perf.particles_work import WORK, log
from screening.analysis.coarse import remove_rigid_rotation
from screening.analysis.kappa import KappaOptions, estimate_kappa, read
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.params import R_LARGE, R_SMALL, PackParams

__all__ = ["PREPARES", "ROWS", "compare", "measure_one", "pending", "options_for", "rows", "scalar_tests"]

PREPARES = ("search", "pressure")
ROWS = WORK / "pressure_response_rows.jsonl"
INFLATION = InflateParams(protocol="step-fire")  # one step, by the default 25 %
A_NOMINAL = 0.5 * (R_SMALL + R_LARGE)  # mean disk radius at radius scale 1 (length)
PERMUTATIONS = 20_000
SCALARS = ("phi", "z", "rattler_fraction", "pressure_after", "non_affine_rms", "non_affine_rms_radial",
           "kappa2_fit", "kappa2_dipole", "kappa2_combined")


def rows() -> list[dict]:
    return [json.loads(line) for line in ROWS.read_text().splitlines() if line] if ROWS.exists() else []


def options_for(r_c: float, r_out: float) -> KappaOptions:
    """The estimator's defaults, but one analysed range for every sample of a scene:
    ``[r_c + ā + 2, r_wall − ā − 1]`` with the nominal mean radius ā = 0.55 (the
    defaults' two and one layers at spacing 1; a sample's own spacing and radius scale
    would move its bins by ~1e-3).  No FE cross-check and no resolution search: neither
    enters κ² or the profile."""
    return KappaOptions(r_min=r_c + A_NOMINAL + 2.0, r_max=r_out - A_NOMINAL - 1.0, fe_check=False,
                        resolution=False)


def _non_affine(x, d, mask, edges) -> tuple[float, float]:
    """rms of the displacement less its binned axisymmetric part, and of its radial
    component alone, over ``mask`` inside ``edges`` (rotation already removed)."""
    r = np.hypot(*x.T)
    er = x / r[:, None]
    et = np.column_stack([-er[:, 1], er[:, 0]])
    dr, dt = np.sum(d * er, axis=1), np.sum(d * et, axis=1)
    b = np.searchsorted(edges, r, side="right") - 1
    keep = mask & (b >= 0) & (b < len(edges) - 1)
    b = b[keep]
    nb = np.bincount(b, minlength=len(edges) - 1)
    res_r = dr[keep] - (np.bincount(b, dr[keep], len(edges) - 1) / np.maximum(nb, 1))[b]
    res_t = dt[keep] - (np.bincount(b, dt[keep], len(edges) - 1) / np.maximum(nb, 1))[b]
    return float(np.sqrt(np.mean(res_r ** 2 + res_t ** 2))), float(np.sqrt(np.mean(res_r ** 2)))


def _analyse(folder) -> dict:
    data = read(folder)
    z = np.load(folder / "inflation.npz")
    opts = options_for(float(z["r_c"]), float(z["r_out"]))
    t0 = time.perf_counter()
    k = estimate_kappa(data.positions, data.displacements, r_in=data.r_in, r_out=data.r_out,
                       centre=data.centre, d0=data.d0, mask=data.mask, options=opts, pressure=data.pressure)
    d, phi_rot = remove_rigid_rotation(data.positions, data.positions + data.displacements)
    edges = np.asarray(k.profile.edges)
    mask = np.ones(len(d), bool) if data.mask is None else data.mask
    na, na_r = _non_affine(data.positions, d, mask, edges)
    return {"edges": edges.tolist(), "d_r": np.asarray(k.profile.d_r).tolist(),
            "d_r_err": np.asarray(k.profile.d_r_err).tolist(), "rotation": phi_rot,
            "non_affine_rms": na, "non_affine_rms_radial": na_r,
            "kappa2_fit": k.fit.kappa2, "kappa2_fit_err": k.fit.kappa2_err,
            "kappa2_dipole": k.dipole.kappa2, "kappa2_dipole_err": k.dipole.kappa2_err,
            "kappa2_combined": k.combined.kappa2, "verdict": k.model, "estimate_s": time.perf_counter() - t0}


def measure_one(n: int, p: float, seed: int, prep: str) -> dict:
    """Pack, inflate and analyse one sample (each step reused where its folder has it)."""
    folder = WORK / f"response_{prep}_n{n}_p{p:g}_s{seed}"
    before = record.loadavg()
    t0 = time.perf_counter()
    pk = pack(PackParams(n=n, pressure=p, seed=seed, prepare=prep), folder, progress=None)
    t1 = time.perf_counter()
    inf = inflate(folder, INFLATION, progress=None)
    t2 = time.perf_counter()
    row = {"n": n, "target_pressure": p, "seed": seed, "prepare": prep, "method": pk["method"],
           "pack_evaluations": pk["force_evaluations"], "pack_wall_s": pk["wall_time_s"],
           "pack_reused": bool(pk.get("reused")), "pressure": pk["pressure"], "phi": pk["phi"], "z": pk["z"],
           "rattler_fraction": pk["n_rattlers"] / n, "inflation": inf["protocol"],
           "inflation_evaluations": inf["force_evaluations"], "inflation_wall_s": inf["wall_time_s"],
           "inflation_reused": bool(inf.get("reused")), "pressure_after": inf["pressure_after"],
           "inflation_fmax": inf["fmax"], "this_call_s": t2 - t0, "pack_call_s": t1 - t0,
           **_analyse(folder), **record.load_span(before)}
    return row


def _welch(a, b) -> tuple[float, float]:
    from scipy import stats

    t = stats.ttest_ind(a, b, equal_var=False)
    return float(t.statistic), float(t.pvalue)


def _perm_p(a, b, statistic, rng) -> float:
    """Two-sided permutation p of ``statistic(a, b)`` (labels shuffled), with the +1
    correction (never 0)."""
    pooled, na = np.concatenate([a, b]), len(a)
    obs = statistic(a, b)
    hits = sum(statistic(*np.split(rng.permutation(pooled, axis=0), [na])) >= obs for _ in range(PERMUTATIONS))
    return float((hits + 1) / (PERMUTATIONS + 1))


def _abs_mean_diff(a, b):
    return abs(float(np.mean(a) - np.mean(b)))


def scalar_tests(a, b, rng) -> dict:
    """Means, seed sd, Welch t and p, permutation p of |mean difference|, KS p."""
    from scipy import stats

    a, b = np.asarray(a, float), np.asarray(b, float)
    t, pw = _welch(a, b)
    return {"search": [float(a.mean()), float(a.std(ddof=1)), len(a)],
            "pressure": [float(b.mean()), float(b.std(ddof=1)), len(b)],
            "welch_t": t, "welch_p": pw, "permutation_p": _perm_p(a, b, _abs_mean_diff, rng),
            "ks_p": float(stats.ks_2samp(a, b).pvalue)}


def _sum_t2(a, b):
    """Σ over bins of Welch's t² (the profile's global statistic)."""
    va, vb = a.var(axis=0, ddof=1) / len(a), b.var(axis=0, ddof=1) / len(b)
    return float(np.sum((a.mean(axis=0) - b.mean(axis=0)) ** 2 / (va + vb)))


def profile_test(a, b, rng) -> dict:
    """The d_r profiles (seeds × bins): per-bin Welch p, and one permutation p of Σ t²
    over all bins (seeds shuffled between the preparations whole, so the bins'
    correlation is kept)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    per_bin = [_welch(a[:, j], b[:, j]) for j in range(a.shape[1])]
    return {"search_mean": a.mean(axis=0).tolist(), "search_sd": a.std(axis=0, ddof=1).tolist(),
            "pressure_mean": b.mean(axis=0).tolist(), "pressure_sd": b.std(axis=0, ddof=1).tolist(),
            "bin_welch_p": [p for _, p in per_bin], "sum_t2": _sum_t2(a, b),
            "permutation_p": _perm_p(a, b, _sum_t2, rng),
            "bins_p_below_0.05": int(sum(p < 0.05 for _, p in per_bin))}


def compare(rs: list[dict]) -> dict:
    """Per (N, P) with at least two seeds of each preparation: every scalar's tests and
    the profile test.  Seeds are matched: only seeds that both preparations finished."""
    out = {}
    for n, p in sorted({(r["n"], r["target_pressure"]) for r in rs}):
        by = {prep: {r["seed"]: r for r in rs if (r["n"], r["target_pressure"], r["prepare"]) == (n, p, prep)}
              for prep in PREPARES}
        seeds = sorted(set(by["search"]) & set(by["pressure"]))
        if len(seeds) < 2:
            continue
        a, b = ([by[prep][s] for s in seeds] for prep in PREPARES)
        if len({tuple(r["edges"]) for r in a + b}) != 1:
            raise RuntimeError(f"N = {n}, P = {p:g}: the samples' bins differ; the profiles cannot be compared")
        rng = np.random.default_rng(12345)
        cell = {"seeds": seeds, "edges": a[0]["edges"],
                "scalars": {q: scalar_tests([r[q] for r in a], [r[q] for r in b], rng) for q in SCALARS},
                "profile": profile_test([r["d_r"] for r in a], [r["d_r"] for r in b], rng)}
        out[f"{n}/{p:g}"] = cell
    return out


def markdown(stats: dict) -> list[str]:
    lines = ["## Inflation response (one-step 25 % inflation, step-fire)", "",
             "Two-sample tests between the preparations, the same seeds: Welch's t-test, a permutation test "
             f"of |mean difference| ({PERMUTATIONS} label shuffles) and Kolmogorov-Smirnov; ± is the seed sd. "
             "d_r profile: the estimator's fit bins (one range for all samples), per-bin Welch p and one "
             "permutation test of Σ_bins t² (whole samples shuffled).", ""]
    cells = []
    for key, c in stats.items():
        n, p = key.split("/")
        for q, t in c["scalars"].items():
            fmt = (lambda v: f"{v:.3g}") if "kappa" in q else (lambda v: f"{v:.5g}")
            cells.append([n, p, q, f"{fmt(t['search'][0])} ± {t['search'][1]:.2g} ({t['search'][2]})",
                          f"{fmt(t['pressure'][0])} ± {t['pressure'][1]:.2g} ({t['pressure'][2]})",
                          f"{t['welch_t']:.2f}", f"{t['welch_p']:.3f}", f"{t['permutation_p']:.3f}",
                          f"{t['ks_p']:.3f}"])
        pr = c["profile"]
        cells.append([n, p, f"d_r profile ({len(pr['bin_welch_p'])} bins)", "", "", f"Σt² {pr['sum_t2']:.1f}",
                      f"{pr['bins_p_below_0.05']} bins < 0.05", f"{pr['permutation_p']:.3f}", ""])
    lines += record.table(["N", "P", "quantity", "search: mean ± sd (seeds)", "pressure: mean ± sd (seeds)",
                           "Welch t", "Welch p", "perm. p", "KS p"], cells)
    for key, c in stats.items():
        pr = c["profile"]
        e = np.asarray(c["edges"])
        lines += ["", f"d_r profile, N/P = {key} (mean ± seed sd; bin centre r):", ""]
        lines += record.table(["r", "search d_r", "pressure d_r", "Welch p"], [
            [f"{0.5 * (e[j] + e[j + 1]):.2f}", f"{pr['search_mean'][j]:.4g} ± {pr['search_sd'][j]:.2g}",
             f"{pr['pressure_mean'][j]:.4g} ± {pr['pressure_sd'][j]:.2g}", f"{pr['bin_welch_p'][j]:.3f}"]
            for j in range(len(e) - 1)])
    return lines


def sample_lines(rs: list[dict]) -> list[str]:
    cells = [[r["n"], f"{r['target_pressure']:g}", r["seed"], r["prepare"], r["pack_evaluations"],
              f"{r['pack_wall_s']:.0f}", r["inflation_evaluations"], f"{r['inflation_wall_s']:.0f}",
              f"{r['pressure_after']:.4g}", f"{r['non_affine_rms']:.4f}", f"{r['kappa2_fit']:.3g}",
              f"{r['kappa2_dipole']:.3g}", r["verdict"],
              f"{r['loadavg_before'][0]:.1f}-{r['loadavg_after'][0]:.1f}"]
             for r in sorted(rs, key=lambda r: (-r["target_pressure"], r["seed"], r["prepare"]))]
    return ["", "Samples (pack and inflation wall times as first measured; load over this sample's call):", ""] + \
        record.table(["N", "P", "seed", "prepare", "pack evals", "pack s", "inflation evals", "inflation s",
                      "P after", "non-affine rms", "κ² fit", "κ² dipole", "verdict", "load"], cells)


def pending(ns, pressures, seeds, rows_done):
    """``(n, P, seed, prepare)`` of every sample not among ``rows_done`` (rows with
    ``n``, ``target_pressure``, ``seed``, ``prepare``), in the order given, both
    preparations of a seed one after the other."""
    done = {(r["n"], r["target_pressure"], r["seed"], r["prepare"]) for r in rows_done}
    return [key for n in ns for p in pressures for seed in seeds for prep in PREPARES
            if (key := (n, p, seed, prep)) not in done]


def measure(ns, pressures, seeds):
    """Every (N, P, seed) with both preparations, pressures in the order given; a row
    appended (and the report rewritten by ``after``) after each sample."""
    ROWS.parent.mkdir(parents=True, exist_ok=True)
    for n, p, seed, prep in pending(ns, pressures, seeds, rows()):
        row = measure_one(n, p, seed, prep)
        log(f"response N={n} P={p:g} seed={seed} {prep}: pack {row['pack_evaluations']} "
            f"({row['pack_wall_s']:.0f} s), inflation {row['inflation_evaluations']} "
            f"({row['inflation_wall_s']:.0f} s), kappa2 fit {row['kappa2_fit']:.3g}")
        with open(ROWS, "a") as fh:
            fh.write(json.dumps(row) + "\n")
        yield row
