r"""End-to-end calibration of the κ rule: particle data through the public API.

Every seed builds a particle field and calls :func:`screening.analysis.kappa.estimate_kappa`
on it, so the whole path a user's data takes is calibrated: positions → fitted centre
and rigid-rotation removal → binning → fit and dipole → the rule.  (The older
``bench_kappa_calibration`` draws per-sector bin sums directly.)

Cells
-----
* ``disks``: N random disks (uniform in the annulus of an N-disk packing at the
  measured density, :func:`~screening.analysis.kappa.synthetic.scene_for`), the exact
  Eq. 1 field (or Eq. 2 for a coverage cell) with d0 = 1.25, plus white noise
  ``noise`` × d0 per component.
* ``real``: a shipped N = 45 000 run (P = 50, or ``_P0.1``; its own non-affine noise):
  the angular mean of d_r and d_θ (fine radial bins, interpolated) is replaced by the
  exact Eq. 1 (or Eq. 2) field; each resample assembles the 16 angular sectors from
  sectors of the run drawn with replacement and rotated into place — one by one (no
  suffix: optimistic, it removes the covariance between neighbouring sectors), in
  aligned blocks of 2 or 4 (``_b2``, ``_b4``, round 3), or in **circular** blocks of 2
  (``_cb2``: a block may start at any sector and wrap past 2π; round 4's real cells).
  ``_pool20k``: the same draw from the sectors of five measured N = 20 000 elastic runs
  (:mod:`benchmarks.calibration.elastic_runs`; ``20k_s4`` … each alone, diagnosis).
* ``runs``: independent measured runs, one per row — N = 2000 packings at P = 0.4 with
  a 25 % step-damped inflation, one per seed (``elastic_runs ensemble``), each with the
  ensemble's mean profile (without itself) replaced by the exact field, so each row
  carries a real run's whole noise, its ring-mean deviation included: no sector is
  moved.  ``_g5``: the pooled analysis (``Samples``) of five consecutive runs per row;
  ``_p29.35``: the same scene at P = 29.35 (200 runs).
  A sector resample cannot reproduce that deviation: reassembling sectors of one run
  (or of several) breaks the cancellation between its sectors that keeps a real run's
  ring mean quiet, so the ``real`` worlds are noisier than the runs they come from.

Measured per cell: the rule's p (rejection at α = 0.01 and 0.05 from the same p), the
verdicts, and z = (κ² − κ²_true)/σ for the combined, fit and dipole κ² (two-sided 1σ
coverage, sd(z)), with the symmetric error and (round 4) the studentised interval;
the sector block the rule chose and the correlation it chose it from.  Options:
``KappaOptions(resolution=False, graded=False, fe_check=False)`` without scans (none of
them changes the verdict, the p or κ²).

Resumable: each finished seed is appended to ``benchmarks/results/kappa_e2e_raw_r5/CELL.jsonl``;
a rerun skips the seeds it has.  Round 5 (``raw_r5``) runs the current rule (the
combination's weights from the parametric world, :mod:`screening.analysis.kappa.bootstrap`)
on FRESH seeds 600 000 + i, above every seed used before; round 4 (``raw_r4``,
500 000 + i) holds the rule with sector blocks from the data and the bootstrap's
weights (:mod:`screening.analysis.kappa.angular`); round 3 (``raw_r3``, 400 000 + i) and
round 2 (``raw_r2``: disks 100 000 + i, real 0 + i) the one before (i.i.d. sectors),
``raw`` the first.  The report takes each cell from the newest round that has all
its seeds, else from the round with the most rows, and names it.  Cells named on the
command line run in the order given.  ``python -m benchmarks.calibration.bench_kappa_e2e run
[CELL ...]`` computes, ``... report`` writes ``benchmarks/results/kappa_calibration_e2e.{json,md}``
from the raw files and the tables into docs/kappa.md; ``... diag SEEDS [CELL ...]`` runs
the first SEEDS seeds of diagnosis cells (:data:`DIAG_CELLS`: round 4's four real cells
and white noise 0.4 d0, on round 4's seeds 500 000 + i) with the current rule into
``kappa_e2e_diag_r5/`` and prints each beside round 4's rows of the same seeds (a
paired comparison; round 4's own diagnosis cells, the rule's block forced to 1, 2 or
"auto", are in ``kappa_e2e_diag_r4/``).  For the real cells the report also splits the
resamples by whether they drew the run's most influential sector
(:func:`~benchmarks.calibration.kappa_e2e_stats.extreme_split`).  Run it as ``nice -n 19 python -m
benchmarks.calibration.bench_kappa_e2e run``.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks import record
from benchmarks.calibration.kappa_e2e_tables import report, tables
from benchmarks.calibration.kappa_e2e_stats import SECTORS, coverage, extreme_split, source_sectors
from benchmarks.calibration.kappa_e2e_worlds import field, world_noise
from screening.analysis.kappa import KappaOptions, Sample, Samples, estimate_kappa

__all__ = ["Cell", "CELLS", "world_noise", "field", "run_cell", "summary", "source_sectors", "extreme_split", "main"]

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results"
RAW_R2, RAW_R3 = RESULTS / "kappa_e2e_raw_r2", RESULTS / "kappa_e2e_raw_r3"
RAW_R4 = RESULTS / "kappa_e2e_raw_r4"
#: round 5 (the combination's weights from the parametric world): fresh seeds 600 000 + i
RAW = RESULTS / "kappa_e2e_raw_r5"
#: round 4's diagnosis cells (rule candidates on subsets), not in the report
RAW_DIAG_R4 = RESULTS / "kappa_e2e_diag_r4"
#: round 5's diagnosis subsets: the current rule on round 4's seeds (500 000 + i), so
#: each row pairs with round 4's row of the same seed
RAW_DIAG = RESULTS / "kappa_e2e_diag_r5"
#: first seed of round 4 (above every seed used before: r2: 0-499 and 100 000-100 499;
#: the earlier independent check: 300 000-300 499; r3: 400 000-400 999), and of round 5
FRESH_R4, FRESH = 500_000, 600_000
#: the first seed of each round's raw folder
FIRST_SEED = {"kappa_e2e_raw_r4": FRESH_R4, "kappa_e2e_raw_r5": FRESH,
              "kappa_e2e_diag_r4": FRESH_R4, "kappa_e2e_diag_r5": FRESH_R4}
OPTIONS = dict(resolution=False, graded=False, fe_check=False, exclude_layers=(), node_offsets=())


@dataclass(frozen=True)
class Cell:
    """One calibration cell: ``kind`` "disks", "real" or "runs", size, white noise [d0],
    κ r_out, seeds; for ``real`` the shipped run (a key of ``REAL_RUNS``) or pool of
    measured runs (a key of :data:`~benchmarks.calibration.elastic_runs.POOLS`) its
    noise comes from, how many adjacent sectors are drawn as one block and whether the
    blocks are circular (any of the 16 sectors may start one, wrapping past 2π) or
    aligned (round 3's ``_b2``: only blocks starting at a multiple of ``block``); the
    rule's angular sectors, and its sector block (None: the rule's default, "auto");
    for ``runs`` the samples per row (``group`` > 1: the pooled analysis of that many
    consecutive runs, ``seeds`` groups) and the ensemble (a key of
    :data:`~benchmarks.calibration.elastic_runs.ENSEMBLES`)."""

    kind: str
    n: int
    noise: float
    kappa_r_out: float
    seeds: int
    run: str = "P50"
    block: int = 1
    sectors: int = 16
    circular: bool = False
    rule_block: int | str | None = None
    group: int = 1
    ensemble: str = "p0.4"

    @property
    def name(self):
        tail = f"_{self.run}" if self.kind == "real" and self.run != "P50" else ""
        if self.kind == "real" and self.block != 1:
            tail += f"_{'c' if self.circular else ''}b{self.block}"
        tail += f"_s{self.sectors}" if self.sectors != 16 else ""
        tail += f"_L{self.rule_block}" if self.rule_block is not None else ""
        tail += f"_g{self.group}" if self.group != 1 else ""
        tail += f"_{self.ensemble}" if self.kind == "runs" and self.ensemble != "p0.4" else ""
        return f"{self.kind}_n{self.n}_noise{self.noise:g}_kr{self.kappa_r_out:g}{tail}"


def _cb2(kr, seeds, run="P50", n=45000, **kw):
    """A real-noise cell of round 4: circular blocks of 2 adjacent sectors."""
    return Cell("real", n, 0.0, kr, seeds, run, block=2, circular=True, **kw)


#: round 4's cells first (the rule with its sector block from the data), then the
#: earlier ones (their rows are round 3's or round 2's rule unless rerun into ``raw_r4``)
CELLS = (_cb2(0.0, 500), _cb2(0.0, 500, "P0.1"), _cb2(2.0, 500), _cb2(2.0, 500, "P0.1"),
         Cell("disks", 20000, 0.4, 0.0, 500), Cell("disks", 5000, 0.4, 0.0, 500),
         Cell("disks", 20000, 0.4, 2.0, 500), Cell("disks", 80000, 0.4, 0.0, 1000),
         Cell("real", 45000, 0.0, 0.0, 1000), Cell("real", 45000, 0.0, 2.0, 500),
         Cell("disks", 20000, 0.1, 0.0, 500),
         Cell("disks", 5000, 0.1, 0.0, 500), Cell("disks", 5000, 0.6, 0.0, 500),
         Cell("disks", 20000, 0.6, 0.0, 500),
         Cell("real", 45000, 0.0, 0.0, 500, "P0.1"), Cell("real", 45000, 0.0, 0.0, 500, block=2),
         Cell("real", 45000, 0.0, 0.0, 500, "P0.1", block=2),
         Cell("real", 45000, 0.0, 0.0, 500, block=2, sectors=8),
         Cell("real", 45000, 0.0, 0.0, 300, block=4, sectors=8),
         _cb2(0.0, 500, "pool20k", n=20000), _cb2(2.0, 500, "pool20k", n=20000),
         Cell("runs", 2000, 0.0, 0.0, 500), Cell("runs", 2000, 0.0, 2.0, 500),
         Cell("runs", 2000, 0.0, 0.0, 100, group=5), Cell("runs", 2000, 0.0, 2.0, 100, group=5),
         Cell("runs", 2000, 0.0, 0.0, 200, ensemble="p29.35"), Cell("runs", 2000, 0.0, 2.0, 200, ensemble="p29.35"),
         Cell("runs", 2000, 0.0, 0.0, 40, group=5, ensemble="p29.35"))
#: round 4's diagnosis cells (in ``kappa_e2e_diag_r4``, not in the report): the
#: round-4 real cells with the old rule (sector block 1) and with block 2 fixed
DIAG_CELLS_R4 = tuple(_cb2(kr, 500, run, rule_block=L) for kr in (0.0, 2.0)
                      for run in ("P50", "P0.1") for L in (1, 2, "auto"))
#: round 5's diagnosis cells (``diag``: into ``kappa_e2e_diag_r5`` on round 4's seeds):
#: the four real cells and white noise 0.4 d0 at N = 5 000 / 20 000, the current rule;
#: then each measured N = 20 000 elastic run of the pool alone (its own extreme sectors)
DIAG_CELLS = CELLS[:7] + tuple(_cb2(0.0, 200, f"20k_{k}", n=20000) for k in ("s4", "s5", "s6", "s5g", "s6g"))


def _pooled_one(cell, seed, index):
    """Row ``index`` of a ``runs`` cell with ``group`` > 1: the pooled analysis of runs
    ``group · index`` … ``group · (index + 1) − 1`` (combined κ² with the sample-to-sample
    spread; fit and dipole of the pooled profile with the within-sample errors)."""
    items = []
    for i in range(cell.group * index, cell.group * (index + 1)):
        x, d, r_in, r_out = field(cell, seed, i)
        items.append(Sample(x, d, label=f"run {i}"))
    t = time.perf_counter()
    res = estimate_kappa(Samples(tuple(items)), r_in=r_in, r_out=r_out, options=KappaOptions(seed=seed, **OPTIONS))
    fit, dip = res.pooled.fit, res.pooled.dipole
    return {"seed": seed, "p": res.p_value, "p_within": res.p_value_within, "model": res.model,
            "dipole_p": dip.p_value, "kappa2": res.kappa2, "kappa2_err": res.kappa2_err,
            "kappa2_err_within": res.kappa2_err_within, "null_inflation": res.null_inflation,
            "fit_kappa2": fit.kappa2, "fit_kappa2_err": fit.kappa2_err, "dipole_kappa2": dip.kappa2,
            "dipole_kappa2_err": dip.kappa2_err, "kappa2_true": (cell.kappa_r_out / r_out) ** 2,
            "heterogeneity_p": res.heterogeneity.p_heterogeneity, "s": time.perf_counter() - t}


def _one(cell, seed, index=None):
    if cell.kind == "runs" and cell.group > 1:
        return _pooled_one(cell, seed, index)
    x, d, r_in, r_out = field(cell, seed, index)
    t = time.perf_counter()
    rule = {} if cell.rule_block is None else {"sector_block": cell.rule_block}
    res = estimate_kappa(x, d, r_in=r_in, r_out=r_out,
                         options=KappaOptions(seed=seed, sectors=cell.sectors, **OPTIONS, **rule))
    k2 = (cell.kappa_r_out / r_out) ** 2
    blk = res.fit.sector_block
    iv = {f"{k}_lower": getattr(b_, "interval").lower for k, b_ in
          (("kappa2", res.combined), ("fit_kappa2", res.fit), ("dipole_kappa2", res.dipole))} | \
        {f"{k}_upper": getattr(b_, "interval").upper for k, b_ in
         (("kappa2", res.combined), ("fit_kappa2", res.fit), ("dipole_kappa2", res.dipole))}
    return iv | {"seed": seed, "p": res.fit.p_value, "block": blk.block,
            "lag1": blk.lag1_correlation, "model": res.model, "dipole_p": res.dipole.p_value,
            "kappa2": res.combined.kappa2, "kappa2_err": res.combined.kappa2_err,
            "fit_kappa2": res.fit.kappa2, "fit_kappa2_err": res.fit.kappa2_err,
            "dipole_kappa2": res.dipole.kappa2, "dipole_kappa2_err": res.dipole.kappa2_err,
            "kappa2_true": k2, "goodness_p": res.goodness_p, "s": time.perf_counter() - t}


def _done(path):
    if not path.exists():
        return {}
    out = {}
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:  # a line cut by a kill: recomputed
            continue
        out[row["seed"]] = row
    return out


def run_cell(cell, raw=RAW, seeds=None):
    """Compute the missing seeds of ``cell`` (its first ``seeds``, default all) into
    ``raw``, appending each to its raw file; seed i is ``FIRST_SEED[raw.name] + i``."""
    raw.mkdir(parents=True, exist_ok=True)
    path = raw / f"{cell.name}.jsonl"
    have = _done(path)
    first = FIRST_SEED[raw.name]
    with path.open("a") as f:
        for seed in range(cell.seeds if seeds is None else seeds):
            if seed in have:
                continue
            f.write(json.dumps(_one(cell, first + seed, seed) | {"seed": seed,
                                                           "seed_used": first + seed}) + "\n")
            f.flush()


def _cell_summary(cell):
    """The summary of ``cell`` from the newest round whose seeds are complete, else
    from whichever round has most; None if none has 10 rows."""
    got = [(raw, list(_done(raw / f"{cell.name}.jsonl").values()))
           for raw in (RAW, RAW_R4, RAW_R3, RAW_R2)]
    full = [g for g in got if len(g[1]) >= cell.seeds]
    raw, rows = full[0] if full else max(got, key=lambda g: len(g[1]))
    if len(rows) < 10:
        return None
    used = [r.get("seed_used", r["seed"] + (100_000 if cell.kind == "disks" else 0)) for r in rows]
    return summary(cell, rows) | {"raw": raw.name, "seed_range": f"{min(used)}-{max(used)}"}


def summary(cell, rows):
    """Rejection counts, verdicts and coverage of one cell's rows."""
    p = np.array([r["p"] for r in rows])
    n = len(rows)
    out = {"cell": cell.name, "kind": cell.kind, "n": cell.n, "noise": cell.noise,
           "kappa_r_out": cell.kappa_r_out, "seeds": n,
           "rescaled": any("errors_rescaled" in r for r in rows),
           "s_per_analysis": float(np.mean([r["s"] for r in rows])),
           "verdicts": {m: sum(r["model"] == m for r in rows) for m in
                        ("elastic", "elastic_compliant", "screened", "localised", "no_fit")}}
    for a in (0.01, 0.05):
        out[f"reject_{a}"] = int(np.sum(p < a))
        out[f"band_{a}"] = record.binomial_band(n, a)
        out[f"dipole_reject_{a}"] = int(np.sum(np.array([r["dipole_p"] for r in rows]) < a))
    for name, key in (("combined", "kappa2"), ("fit", "fit_kappa2"), ("dipole", "dipole_kappa2")):
        v = np.array([(r[key], r[f"{key}_err"], r["kappa2_true"]) for r in rows], float)
        out[name] = coverage(v[:, 0] - v[:, 2], v[:, 1])
        if all(f"{key}_lower" in r for r in rows):
            # the studentised interval: the lower error where κ² lies above the truth
            lu = np.array([(r[f"{key}_lower"], r[f"{key}_upper"]) for r in rows], float)
            dev = v[:, 0] - v[:, 2]
            out[f"{name}_t"] = coverage(dev, np.where(dev > 0, lu[:, 0], lu[:, 1]))
    out["band_inside"], out["band_tail"] = record.binomial_band(n, 0.6827), record.binomial_band(n, 0.1587)
    if all("block" in r for r in rows):
        out["block2"] = int(sum(r["block"] == 2 for r in rows))
        out["lag1_mean"] = float(np.nanmean([r["lag1"] for r in rows]))
    if cell.kind == "real" and len(rows) >= 50:
        out["extreme"] = extreme_split(cell, rows, len(world_noise(cell.run)))
    return out


def _diag(seeds, names):
    """``diag SEEDS [CELL ...]``: the first SEEDS seeds of diagnosis cells into
    ``RAW_DIAG``, then one line per cell (size, sd(z), the blocks chosen)."""
    by_name = {c.name: c for c in DIAG_CELLS}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise SystemExit(f"unknown diagnosis cells {unknown}; known: {sorted(by_name)}")
    for c in [by_name[n] for n in names] or DIAG_CELLS:
        run_cell(c, RAW_DIAG, seeds)
        for raw in (RAW_DIAG, RAW_R4):  # round 4's rows of the same seeds: a paired comparison
            rows = [r for r in _done(raw / f"{c.name}.jsonl").values() if r["seed"] < seeds]
            if len(rows) >= 10:
                _diag_line(c, rows, raw.name)


def _diag_line(c, rows, label):
    """One line of :func:`_diag`: size, sd(z), inside / above / below, blocks chosen."""
    s = summary(c, rows)
    print(label, c.name, f"n={s['seeds']} p<0.01 {s['reject_0.01']} {s['band_0.01']} p<0.05 "
          f"{s['reject_0.05']} {s['band_0.05']} dip {s['dipole_reject_0.01']}/"
          f"{s['dipole_reject_0.05']} screened {s['verdicts']['screened']} | sd(z) " +
          " ".join(f"{k} {s[k]['z_std']:.3f}±{s[k]['z_std_se']:.3f} in {s[k]['inside']} "
                   f"up {s[k]['above']} lo {s[k]['below']}" for k in
                   ("combined", "fit", "dipole", "combined_t", "fit_t", "dipole_t") if k in s)
          + f" | block 2 in {s.get('block2')}, lag1 mean {s.get('lag1_mean', np.nan):+.2f} "
          + (f"| extreme sector {s['extreme']['sector']} ({s['extreme']['influence_sd']:.1f} sd), "
             f"without it {s['extreme']['combined_without']['n']} z mean "
             f"{s['extreme']['combined_without']['z_mean']:+.2f} " if "extreme" in s else "")
          + f"| load {record.loadavg()}", flush=True)


def main(argv):
    cmd, names = (argv[0] if argv else "run"), argv[1:]
    if cmd == "diag":
        return _diag(int(names[0]), names[1:])
    by_name = {c.name: c for c in CELLS}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise SystemExit(f"unknown cells {unknown}; known: {sorted(by_name)}")
    cells = [by_name[n] for n in names] if names else list(CELLS)
    if cmd == "run":
        for c in cells:
            t = time.perf_counter()
            run_cell(c)
            print(c.name, f"{time.perf_counter() - t:.0f} s", flush=True)
        return
    res = {**record.header(), "options": {k: list(v) if isinstance(v, tuple) else v
                                          for k, v in OPTIONS.items()},
           "cells": [s for s in map(_cell_summary, cells) if s]}
    record.write_result("kappa_calibration_e2e", res, report(res))
    record.replace_block(ROOT / "docs" / "kappa.md", "e2e-calibration", "\n".join(tables(res)))


if __name__ == "__main__":
    main(sys.argv[1:])
