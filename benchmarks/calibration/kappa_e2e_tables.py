"""The tables of the end-to-end κ calibration (:mod:`benchmarks.calibration.bench_kappa_e2e`):
its markdown report and the block it writes into docs/kappa.md, from the cell summaries."""

from __future__ import annotations

from benchmarks import record

__all__ = ["report", "tables", "ESTIMATES"]

#: the estimates of the coverage tables: ``_t`` the studentised interval (lower error
#: where κ² lies above the truth), present for round 4's rows
ESTIMATES = ("combined", "fit", "dipole", "combined_t", "fit_t", "dipole_t")


def _ok(lo_hi, v):
    return "✓" if lo_hi[0] <= v <= lo_hi[1] else "✗"


def _blocks(c):
    """How often the rule chose blocks of two sectors, and the mean lag-1 correlation
    it chose from ("-" for rows of earlier rounds, which had no blocks)."""
    if c.get("block2") is None:
        return "-"
    return f"{c['block2']} ({c['lag1_mean']:+.2f})"


def report(res):
    lines = ["# End-to-end calibration of the κ rule (particle data, public API)", "",
             f"Machine: {record.machine_line(res['machine'])}.  Command: `nice -n 19 python -m "
             "benchmarks.calibration.bench_kappa_e2e run` then `... report`.", "",
             "Each seed: particles → `estimate_kappa` (fitted centre, rotation removed, default "
             "binning, fit and dipole, the rule with 200 null-world sector-bootstrap replicates).  "
             "`disks`: random disks with the exact field plus white noise (× d0 = 1.25 per "
             "component); `real`: the shipped N = 45 000, P = 50 run (`_P0.1`: the P = 0.1 one) "
             "with its angular mean replaced by the exact field, sectors resampled (`_b2`, `_b4`: "
             "blocks of 2 or 4 adjacent sectors drawn together; `_s8`: the rule with 8 sectors; "
             "diagnosis cells; `_cb2`: circular blocks of 2, any sector may start one, the cells "
             "of rounds 4 and 5; `_pool20k`: the blocks drawn from five measured N = 20 000 runs); "
             "`runs`: independent measured N = 2000 runs at P = 0.4, one per row, each with the "
             "ensemble's mean profile (without it) replaced by the exact field and nothing resampled "
             "(`_g5`: the pooled analysis of five runs per row).  Rows from `kappa_e2e_raw_r5/` are the current rule (sector "
             "blocks from the data, the combination's weights from the parametric world, "
             "studentised intervals `(t)`); rows from `raw_r4` are round 4's rule (the same "
             "with the bootstrap's weights: fit, dipole and p are unchanged, the combined "
             "κ² and error differ); rows from `raw_r3`/`raw_r2` are the rule before (i.i.d. "
             "sectors; see the seed list).  ✓: inside the 99 % binomial band.", ""]
    return "\n".join(lines + tables(res)) + "\n"


def tables(res) -> list[str]:
    """The size and coverage tables (the report's body and the docs' block)."""
    lines = ["### Size of the rule (κ = 0: exact Eq. 1)", "",
             "| cell | seeds | p < 0.01 | band | p < 0.05 | band | dipole p < 0.01 / 0.05 | "
             "no_fit | blocks of 2 (lag-1 corr.) | s/analysis |", "|---|---|---|---|---|---|---|---|---|---|"]
    for c in res["cells"]:
        if c["kappa_r_out"]:
            continue
        r1, r5 = c["reject_0.01"], c["reject_0.05"]
        lines.append(f"| {c['cell']} | {c['seeds']} | {r1} {_ok(c['band_0.01'], r1)}"
                     f" | {c['band_0.01']} | {r5} {_ok(c['band_0.05'], r5)} | "
                     f"{c['band_0.05']} | {c['dipole_reject_0.01']} / {c['dipole_reject_0.05']} | "
                     f"{c['verdicts']['no_fit']} | {_blocks(c)} | {c['s_per_analysis']:.2f} |")
    lines += ["", "### Power (κ > 0: exact Eq. 2)", "", "| cell | seeds | verdict screened | p < 0.01 |",
              "|---|---|---|---|"]
    for c in res["cells"]:
        if c["kappa_r_out"]:
            lines.append(f"| {c['cell']} | {c['seeds']} | {c['verdicts']['screened']} | {c['reject_0.01']} |")
    lines += ["", "### Two-sided coverage of the 1σ interval of κ²", "",
              "| cell | seeds | estimate | inside | above | below | band inside / tail | sd(z) ± SE | mean z |",
              "|---|---|---|---|---|---|---|---|---|"]
    for c in res["cells"]:
        for name in [n for n in ESTIMATES if n in c]:
            e = c[name]
            sd_ok = "✓" if 0.95 <= e["z_std"] <= 1.05 else "✗"
            tail = c["band_tail"]
            label = name.replace("_t", " (t)")
            lines.append(f"| {c['cell']} | {c['seeds']} | {label} | {e['inside']} "
                         f"{_ok(c['band_inside'], e['inside'])} | {e['above']} {_ok(tail, e['above'])} | "
                         f"{e['below']} {_ok(c['band_tail'], e['below'])} | {c['band_inside']} / "
                         f"{c['band_tail']} | {e['z_std']:.3f} ± {e['z_std_se']:.3f} {sd_ok} | "
                         f"{e['z_mean']:+.2f} |")
    rescaled = [c["cell"] for c in res["cells"] if c.get("rescaled")]
    if rescaled:
        lines += ["", "Cells computed before `error_scale` and converted (errors × √(15/13), exact: "
                      "checked equal to a rerun on seeds 0–2; p unchanged): " + ", ".join(rescaled) + "."]
    return lines + _deviation_table(res) + _extreme_table(res) + [
        "", "Seeds: " + "; ".join(f"{c['cell']} {c['raw']} {c['seed_range']}" for c in res["cells"]),
        "", f"Machine: {record.machine_line(res['machine'])}."]


def _deviation_table(res) -> list[str]:
    """Bias of κ² itself against an error that moves with it (the skewed real noise)."""
    lines = ["", "### κ² deviation against its error", "",
             "sd(z) ± SE: the standard error of a sample sd (sd / √(2(m − 1))); the 0.95–1.05 "
             "window is ±1.6 SE at 500 seeds.  mean Δ / SE: κ² − κ²_true over its standard "
             "error (a bias of κ² shows here, not in mean z); sd Δ / rms err: √((ν − 2)/ν) "
             "when the error is right on average (the errors carry the t factor √(ν/(ν − 2)), "
             "ν = S − 1: 0.93 at 16 sectors, 0.85 at 8); corr: between Δ and the error (a "
             "negative one gives mean z > 0 with an unbiased κ²).", "",
             "| cell | estimate | mean Δ / SE | sd Δ / rms err | corr(Δ, err) |", "|---|---|---|---|---|"]
    for c in res["cells"]:
        for name in ("combined", "fit", "dipole"):
            e = c[name]
            lines.append(f"| {c['cell']} | {name} | {e['dev_mean'] / e['dev_mean_se']:+.1f} | "
                         f"{e['dev_sd'] / e['err_rms']:.3f} | {e['corr_dev_err']:+.2f} |")
    return lines


def _extreme_table(res) -> list[str]:
    """Coverage in the resamples that drew the run's most influential sector and in
    those that did not (real cells)."""
    cells = [c for c in res["cells"] if "extreme" in c]
    if not cells:
        return []
    lines = ["", "### The run's extreme sector: resamples without it and with it", "",
             "The source sector of the world's runs (in a pool: run × 16 + sector) with the most "
             "negative influence on κ² "
             "(least squares of κ² − κ²_true over the cell's resamples on how often each "
             "sector was drawn; in sd of the other sectors' influences).  A resample that drew "
             "no block holding it looks like a clean run to the rule.", "",
             "| cell | sector (influence) | estimate | without: n | mean z | sd z | above / below "
             "| with: n | mean z | sd z | above / below |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in cells:
        x = c["extreme"]
        for name in ("combined", "fit", "dipole"):
            a, b = x[f"{name}_without"], x[f"{name}_with"]
            lines.append(f"| {c['cell']} | {x['sector']} ({x['influence_sd']:+.1f} sd) | {name} | "
                         f"{a['n']} | {a['z_mean']:+.2f} | {a['z_std']:.2f} | {a['above']} / "
                         f"{a['below']} | {b['n']} | {b['z_mean']:+.2f} | {b['z_std']:.2f} | "
                         f"{b['above']} / {b['below']} |")
    return lines
