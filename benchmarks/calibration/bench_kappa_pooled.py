r"""Calibration of the pooled analysis over samples (:func:`screening.analysis.kappa.pooled.analyse_pooled`).

Groups of n synthetic samples of one scene (per-sector bin sums of exact Eq. 1 / Eq. 2
plus the measured per-disk noise, :func:`~screening.analysis.kappa.synthetic.binned_sums`,
N = 20 000 each), each sample with its own true κ²_i = K + τ ε_i (ε_i standard normal;
τ = 0: the samples agree).  Measured per cell: the pooled rule's rejections of Eq. 1
(α = 0.01, 0.05, from the same p; with the widened and the within-only null), the
heterogeneity test's rejections, and z = (κ²_pooled − K)/σ for the error with the
sample-to-sample spread and for the within-sample error alone; the mean pooled error
against n (1/√n when the samples agree); the Q test's power against one shifted sample.

Resumable (``benchmarks/results/kappa_pooled_raw_r2/CELL.jsonl``: the current rule, with
the Hartung–Knapp maximum in the error; the earlier rule's groups stay in
``kappa_pooled_raw/``).  ``run-fresh`` computes ``FRESH_GROUPS`` groups of each named
cell on fresh group numbers (``FRESH_G`` + i, never used while the error rule was
chosen) into ``kappa_pooled_raw_r4/`` (round 4: the Hartung–Knapp error alone and the
verdict's scale mixed over its n − 1 degrees of freedom; round 3's groups, the rule with
the larger of the two errors, stay in ``kappa_pooled_raw_r3/``), reported in a table of
their own.  Cells named on
the command line run in the order given.
``nice -n 19 python -m benchmarks.calibration.bench_kappa_pooled run`` then ``... report``
→ ``benchmarks/results/kappa_pooled.{json,md}``.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks import record
from screening.analysis.kappa import KappaOptions
from screening.analysis.kappa.pooled import analyse_pooled
from screening.analysis.kappa.synthetic import binned_sums, default_binning, scene_for

__all__ = ["Cell", "CELLS", "group", "main"]

ROOT = Path(__file__).resolve().parents[2]
RAW = ROOT / "benchmarks" / "results" / "kappa_pooled_raw_r2"
RAW_FRESH = ROOT / "benchmarks" / "results" / "kappa_pooled_raw_r4"
#: group numbers of the fresh round: above every group used before (raw_r2: 0-199;
#: raw_r3, the rule with the larger of DerSimonian-Laird and Hartung-Knapp: 10 000-10 299)
FRESH_G = 20_000
FRESH_GROUPS = 300
N = 20000
R_IN, R_OUT = scene_for(N)
FINE, GROUP = default_binning(R_IN, R_OUT, 1.01)
OPTIONS = KappaOptions(resolution=False, graded=False, fe_check=False)


@dataclass(frozen=True)
class Cell:
    """``samples`` per group, true κ r_out of the mean, between-sample τ [1/length²],
    ``shift`` added to the last sample's κ² [1/length²], groups."""

    samples: int
    kappa_r_out: float
    tau: float
    shift: float
    groups: int

    @property
    def name(self):
        return f"n{self.samples}_kr{self.kappa_r_out:g}_tau{self.tau:g}_shift{self.shift:g}"


CELLS = (Cell(3, 0.0, 0.0, 0.0, 200), Cell(3, 2.0, 1e-4, 0.0, 150), Cell(3, 0.0, 1e-4, 0.0, 150),
         Cell(3, 2.0, 0.0, 0.0, 150), Cell(2, 2.0, 0.0, 0.0, 20), Cell(8, 2.0, 0.0, 0.0, 20),
         Cell(3, 2.0, 0.0, 3e-4, 30), Cell(6, 2.0, 1e-4, 0.0, 60), Cell(4, 2.0, 0.0, 0.0, 20))


def group(cell, g):
    """The pooled result of group ``g`` of ``cell`` (seeds fixed by cell and group)."""
    rng = np.random.default_rng(7_000_000 + 1000 * g + cell.samples)
    k2 = (cell.kappa_r_out / R_OUT) ** 2
    truth = k2 + cell.tau * rng.standard_normal(cell.samples)
    truth[-1] += cell.shift
    parts = [binned_sums(t, N, R_IN, R_OUT, FINE, GROUP, seed=int(rng.integers(1 << 30)))
             for t in truth]
    return analyse_pooled(parts[0][0], [p[1] for p in parts], FINE, [p[2] for p in parts],
                          r_in=R_IN, r_out=R_OUT, options=KappaOptions(
                              **{**OPTIONS.__dict__, "seed": g}))


def _row(cell, g):
    res = group(cell, g)
    return {"g": g, "p": res.p_value, "p_within": res.p_value_within, "model": res.model,
            "kappa2": res.kappa2, "err": res.kappa2_err, "err_within": res.kappa2_err_within,
            "p_het": res.heterogeneity.p_heterogeneity, "tau2": res.heterogeneity.tau2,
            "err_hk": res.heterogeneity.err_hk,
            "kappa2_true": (cell.kappa_r_out / R_OUT) ** 2,
            "single_err": float(np.mean([s.kappa2_err for s in res.samples]))}


def _rows(cell, raw=RAW):
    path = raw / f"{cell.name}.jsonl"
    out = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue
            out[r["g"]] = r
    return out


def run(cells, fresh=False):
    raw = RAW_FRESH if fresh else RAW
    raw.mkdir(parents=True, exist_ok=True)
    for cell in cells:
        have = _rows(cell, raw)
        todo = range(FRESH_G, FRESH_G + FRESH_GROUPS) if fresh else range(cell.groups)
        with (raw / f"{cell.name}.jsonl").open("a") as f:
            for g in todo:
                if g not in have:
                    f.write(json.dumps(_row(cell, g)) + "\n")
                    f.flush()
        print(cell.name, "done", flush=True)


def summary(cell, rows):
    a = {k: np.array([r[k] for r in rows], float) for k in rows[0] if k != "model"}
    out = {"cell": cell.name, **cell.__dict__, "groups_done": len(rows),
           "band_0.01": record.binomial_band(len(rows), 0.01), "band_0.05": record.binomial_band(len(rows), 0.05),
           "band_inside": record.binomial_band(len(rows), 0.6827),
           "mean_err": float(np.mean(a["err"])), "mean_err_within": float(np.mean(a["err_within"])),
           "mean_single_err": float(np.mean(a["single_err"]))}
    for lvl in (0.01, 0.05):
        out[f"reject_{lvl}"] = int(np.sum(a["p"] < lvl))
        out[f"reject_within_{lvl}"] = int(np.sum(a["p_within"] < lvl))
        out[f"het_{lvl}"] = int(np.sum(a["p_het"] < lvl))
    for name, e in (("err", a["err"]), ("err_within", a["err_within"]), ("err_hk", a["err_hk"])):
        z = (a["kappa2"] - a["kappa2_true"]) / e
        out[f"z_{name}"] = {"inside": int(np.sum(np.abs(z) <= 1)), "sd": float(np.std(z, ddof=1)),
                            "mean": float(np.mean(z))}
    out["hk_score"] = _hk_score(a["kappa2"] - a["kappa2_true"], a["err_hk"], cell.samples)
    return out


def _hk_score(dev, err_hk, k):
    """The Hartung–Knapp pivot dev / σ_HK is t with k − 1 degrees of freedom, whose sd is
    √((k−1)/(k−3)) (infinite for k ≤ 3), so sd(dev / err_hk) cannot be 1 and at k = 3 has no
    limit.  Its normal score Φ⁻¹(F_t(dev / σ_HK)) is standard normal when the pivot is
    right: that sd (± its standard error) is the calibration of the t-interval."""
    from scipy import stats
    t1 = stats.t.ppf(stats.norm.cdf(1.0), k - 1)  # err_hk = t1 σ_HK
    score = stats.norm.ppf(stats.t.cdf(dev / (err_hk / t1), k - 1))
    score = score[np.isfinite(score)]
    sd = float(np.std(score, ddof=1))
    return {"sd": sd, "sd_se": sd / np.sqrt(2 * (len(score) - 1)), "mean": float(np.mean(score)),
            "pivot_sd_expected": float(np.sqrt((k - 1) / (k - 3)) / t1) if k > 3 else math.inf}


def report(res):
    lines = ["# Pooled analysis over samples: calibration on synthetic groups", "",
             f"Machine: {record.machine_line(res['machine'])}.  Command: `nice -n 19 python -m "
             "benchmarks.calibration.bench_kappa_pooled run` then `... report`.", ""]
    fresh = ["", "### Fresh groups (group numbers from FRESH_G, `kappa_pooled_raw_r4/`)", ""]
    return "\n".join(lines + tables(res) + (fresh + tables(res, "fresh")[2:]
                                            if res.get("fresh") else [])) + "\n"


def tables(res, key="cells") -> list[str]:
    """The calibration table of ``res[key]`` (the report's body and the docs' block)."""
    lines = [f"Samples: binned synthetic N = {N} (exact Eq. 1 / Eq. 2 bin means plus the measured "
             "per-disk noise), κ²_i = K + τ ε_i; `shift` is added to the last sample's κ².  "
             "Rejections: the pooled rule's p < α (widened null; within-only in brackets); "
             "heterogeneity: Cochran's Q p < α; z = (κ²_pooled − K)/σ.  err: the reported error, "
             "in the first table (round 2) the larger of DerSimonian–Laird and Hartung–Knapp, in the fresh one (round 4) Hartung–Knapp alone; HK: the t-scaled Hartung–Knapp "
             "half-width alone; HK score: sd ± SE of the normal score of the HK t pivot (1 when "
             "the t-interval is right; sd z of the pivot itself is √((k−1)/(k−3))/t, infinite "
             "at k = 3).", "",
             "| cell | groups | rule p < 0.01 | p < 0.05 | band 0.01 / 0.05 | Q p < 0.01 | Q p < 0.05 "
             "| inside 1σ (err) | sd z (err) | inside 1σ (within) | sd z (within) | inside 1σ (HK) "
             "| HK score sd | band inside | mean err / single err |", "|" + "---|" * 15]
    for c in res[key]:
        lines.append(
            f"| {c['cell']} | {c['groups_done']} | {c['reject_0.01']} ({c['reject_within_0.01']}) | "
            f"{c['reject_0.05']} ({c['reject_within_0.05']}) | {c['band_0.01']} / {c['band_0.05']} | "
            f"{c['het_0.01']} | {c['het_0.05']} | {c['z_err']['inside']} | {c['z_err']['sd']:.2f} | "
            f"{c['z_err_within']['inside']} | {c['z_err_within']['sd']:.2f} | "
            f"{c['z_err_hk']['inside']} | {c['hk_score']['sd']:.2f} ± {c['hk_score']['sd_se']:.2f} | "
            f"{c['band_inside']} | "
            f"{c['mean_err'] / c['mean_single_err']:.3f} |")
    return lines


def main(argv):
    cmd, names = (argv[0] if argv else "run"), argv[1:]
    by_name = {c.name: c for c in CELLS}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise SystemExit(f"unknown cells {unknown}; known: {sorted(by_name)}")
    cells = [by_name[n] for n in names] if names else list(CELLS)
    if cmd in ("run", "run-fresh"):
        run(cells, fresh=cmd == "run-fresh")
        return
    res = {**record.header(), "cells": [summary(c, list(_rows(c).values())) for c in cells
                                        if len(_rows(c)) >= 5],
           "fresh": [summary(c, list(_rows(c, RAW_FRESH).values())) for c in cells
                     if len(_rows(c, RAW_FRESH)) >= 5]}
    record.write_result("kappa_pooled", res, report(res))
    block = tables(res) + (["", "Fresh groups (`kappa_pooled_raw_r4/`, the current rule):", ""] + tables(res, "fresh")[2:]
                           if res["fresh"] else [])
    record.replace_block(ROOT / "docs" / "kappa.md", "pooled-calibration", "\n".join(block))


if __name__ == "__main__":
    main(sys.argv[1:])
