"""Report of a measured sweep: the table, P_c, the five figures, costs, and the paper.

Reads only the small result files of a sweep folder (``result.json``, ``kappa.json``,
``map.npz``, ``packing.json``, ``inflation.json``), so it runs on a fresh checkout.
Writes ``DIR/results.csv``/``results.json`` (via :func:`screening.pipelines.sweep.collect`),
``DIR/figures/fig1..5.{png,pdf}``, ``DIR/transition.json`` and ``DIR/report.md``.

For the comparison with the paper, each pressure's fitted κ² (Eq. 2 fit with its
sector-bootstrap error) is set against the paper's κ = 0.023 (κ² = 5.29e-4) and against
0: ``z_paper = (κ²_fit − 0.023²)/err`` and ``z_zero = κ²_fit/err``; the samples on each
side of the paper's P_c are also combined, and so are the samples at each pressure
(:func:`screening.pipelines.sweep.per_pressure`: the random-effects pool of κ²_fit,
Cochran's Q for whether the samples agree, the between-sample variance in the error;
the inverse-variance mean the report used before, which assumes they agree, beside it
where the two differ).

Run: ``python -m benchmarks.studies.sweep_report benchmarks/results/sweep_N45000``.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np

from benchmarks import record
from screening.pipelines.figures import PAPER_KAPPA, PAPER_P_C, sweep_figures
from screening.provenance import write_json
from screening.pipelines.sweep import collect, per_pressure, pool_rows, task_dir
from screening.pipelines.transition import transition

__all__ = ["PAPER", "report"]

PAPER = {"n": 80000, "r_out": 172.0, "p_c": PAPER_P_C, "p_c_err": 0.3, "kappa": PAPER_KAPPA,
         "kappa_pressure": 0.394, "elastic_pressure": 29.35}


def _json(path):
    return json.loads(path.read_text()) if path.exists() else {}


def _costs(folder):
    pk, inf = _json(folder / "packing.json"), _json(folder / "inflation.json")
    return {"pack_evals": pk.get("force_evaluations"), "pack_s": pk.get("wall_time_s"),
            "inflate_evals": inf.get("force_evaluations"), "inflate_s": inf.get("wall_time_s"),
            "pressure_after": inf.get("pressure_after"),
            "loadavg": inf.get("loadavg") or pk.get("loadavg")}


def _stage(folder):
    """How far an unfinished task got, from the files it saved."""
    if (folder / "inflation_state.npz").exists():
        with np.load(folder / "inflation_state.npz") as z:
            stages = json.loads(str(z["identity"]))["stages"]
            return f"packed, inflation stage {int(z['stage'])}/{stages} saved"
    if (folder / "packing.json").exists():
        return "packed"
    if (folder / "state.npz").exists():
        return "packing, stages saved"
    return "nothing saved yet"


def _unfinished(root, sweep):
    """(P, sample, stage) of each unfinished task: sample 0 of every pressure, and the
    further samples that were started (they are added pressure by pressure)."""
    out = []
    for p in sweep.get("pressures", []):
        for s in range(int(sweep.get("samples", 1))):
            folder = task_dir(root, p, s)
            if not (folder / "result.json").exists() and (s == 0 or folder.exists()):
                out.append((p, s, _stage(folder)))
    return out


def _combined(lines, low):
    """The samples below (``low``) or at and above the paper's P_c pooled
    (:func:`~screening.pipelines.sweep.pool_rows`: random effects over κ²_fit), beside
    the inverse-variance mean used before, the χ²/dof of their scatter, and how many
    samples the κ² < 0 form fits best (lowest χ²/dof of the four models)."""
    sel = [row for row in lines if (row["pressure_target"] < PAPER["p_c"]) == low
           and row["kappa2_fit_err"]]
    if not sel:
        return None
    pool = pool_rows(sel)
    mean, err = pool.value, pool.err
    chi2 = [[row[c] for c in ("chi2_dof_elastic", "chi2_dof_elastic_compliant",
                              "chi2_dof_screened", "chi2_dof_localised")] for row in sel]
    return {"side": "P < P_c(paper)" if low else "P >= P_c(paper)", "samples": len(sel),
            "kappa2_fit_mean": mean, "kappa2_fit_mean_err": err,
            "kappa2_fit_ivw_mean": pool.mean_fixed, "kappa2_fit_ivw_err": pool.err_within,
            "p_heterogeneity": pool.p_heterogeneity, "tau2": pool.tau2,
            "scatter_chi2_dof": pool.q / pool.dof if pool.dof else None,
            "z_zero": mean / err, "z_paper": (mean - PAPER["kappa"] ** 2) / err,
            "localised_best": sum(1 for c in chi2 if None not in c and min(c) == c[3])}


def _fmt(v, spec=".3g"):
    return "—" if v is None else format(v, spec)


def report(sweep_dir):
    """Write the report of the sweep folder ``sweep_dir`` (see the module docstring);
    returns what ``report.json`` holds."""
    root = Path(sweep_dir)
    table = collect(root)
    rows = table["rows"]
    if not rows:
        raise SystemExit(f"{root}: no finished task")
    trans = transition(rows) if len({r["pressure_target"] for r in rows}) > 1 else None
    figures = [str(p) for p in sweep_figures(root)] if trans else []
    lines = _report_rows(root, rows)
    sweep = table["sweep"]
    combined = [c for c in (_combined(lines, False), _combined(lines, True)) if c]
    pools = per_pressure(rows)
    out = {"sweep": sweep, "rows": lines, "combined": combined,
           "per_pressure": [p.to_dict() for p in pools], "transition": trans,
           "paper": PAPER, "figures": figures, **record.header()}
    write_json(root / "transition.json", trans or {})
    record.write_result("report", out, folder=root)
    md = (_head_lines(root, rows, sweep, out) + _table_lines(lines) + _combined_lines(combined)
          + _pressure_lines(pools) + _transition_lines(trans) + _figure_lines(root, figures))
    record.write_markdown(root / "report.md", "\n".join(md))
    print("\n".join(md))
    return out


def _report_rows(root, rows) -> list[dict]:
    """Each finished task's row of the table, with its z-scores against 0 and the paper's κ²
    and its costs."""
    k2p = PAPER["kappa"] ** 2
    lines = []
    for r in rows:
        c = _costs(task_dir(root, r["pressure_target"], r["sample"]))
        err = r["kappa2_fit_err"]
        lines.append({**{k: r[k] for k in ("pressure_target", "sample", "pressure", "phi", "z",
                                           "model", "kappa", "kappa2_fit", "kappa2_fit_err",
                                           "kappa2_dipole", "kappa2_dipole_err",
                                           "chi2_dof_elastic", "chi2_dof_elastic_compliant",
                                           "chi2_dof_screened", "chi2_dof_localised")},
                      "z_zero": r["kappa2_fit"] / err if err else None,
                      "z_paper": (r["kappa2_fit"] - k2p) / err if err else None, **c})
    return lines


def _head_lines(root, rows, sweep, out) -> list[str]:
    """The title, the machines, the commands and how far the sweep got."""
    n = rows[0]["n"]
    pressures = " ".join(f"{p:g}" for p in sweep.get("pressures", []))
    done = sorted({r["pressure_target"] for r in rows}, reverse=True)
    missing = _unfinished(root, sweep)
    ran_on = sorted({(r.get("machine") or {}).get("cpu") or "not recorded" for r in rows})
    md = [f"# Measured sweep, N = {n}", "",
          f"Report written on: {record.machine_line(out['machine'])}.  Tasks ran on (2-core machines, one "
          f"per session; compare wall times only within one machine): {'; '.join(ran_on)}.  "
          f"Versions: " + ", ".join(f"{k} {v}" for k, v in out["versions"].items()) + ".", "",
          "Commands (resumable: rerunning the first continues unfinished tasks and adds "
          "missing samples; it was run as two or three processes on disjoint pressure "
          "lists, the same command with fewer pressures or samples each):", "", "```",
          f"screening sweep --n {n} --pressures {pressures} --samples {sweep.get('samples', 1)} --seed "
          f"{sweep['system']['seed']} --out {root} --omp-threads 1",
          f"python -m benchmarks.studies.sweep_report {root}", "```", "",
          f"Finished pressures: {', '.join(f'{p:g}' for p in done)}"
          + ("; still to run: " + ", ".join(f"P = {p:g} sample {s} ({st})"
                                            for p, s, st in missing) + "."
             if missing else "."),
          ""]
    return md


def _table_lines(lines) -> list[str]:
    """The table, one line per finished task, and the particle time in all."""
    md = ["| P target | sample | P virial | φ | Z | verdict | κ²_fit ± err | κ²_dipole ± err | χ²/dof Eq.1 / "
          "Ar+B/r / Eq.2 / κ²<0 | κ²_fit vs 0, vs 0.023² [σ] | pack evals, s | inflate evals, s | P after "
          "inflation |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in lines:
        md.append(
            f"| {row['pressure_target']:g} | {row['sample']} | {row['pressure']:.4g} | "
            f"{row['phi']:.4f} | {row['z']:.3f} | "
            f"{row['model']} | {row['kappa2_fit']:.2e} ± {row['kappa2_fit_err']:.1e} | "
            f"{row['kappa2_dipole']:.2e} ± {row['kappa2_dipole_err']:.1e} | "
            f"{_fmt(row['chi2_dof_elastic'])} / {_fmt(row['chi2_dof_elastic_compliant'])} / "
            f"{_fmt(row['chi2_dof_screened'])} / {_fmt(row['chi2_dof_localised'])} | "
            f"{_fmt(row['z_zero'], '+.1f')}, "
            f"{_fmt(row['z_paper'], '+.1f')} | {_fmt(row['pack_evals'], 'd')}, "
            f"{_fmt(row['pack_s'], '.0f')} | {_fmt(row['inflate_evals'], 'd')}, "
            f"{_fmt(row['inflate_s'], '.0f')} | {_fmt(row['pressure_after'], '.3g')} |")
    total = sum((row["pack_s"] or 0) + (row["inflate_s"] or 0) for row in lines)
    md += ["", f"Particle time of the finished tasks: {total / 3600:.1f} core-hours "
               f"(one LAMMPS rank per task, two or three tasks at a time, load ~2–5).", ""]
    return md


def _old(value, err, old, old_err):
    """The inverse-variance numbers in brackets where they differ from the pool's."""
    same = math.isclose(value, old, rel_tol=1e-9, abs_tol=1e-15) and math.isclose(err, old_err)
    return "" if same else f" (inverse-variance {old:.2e} ± {old_err:.1e})"


def _combined_lines(combined) -> list[str]:
    """The samples on each side of the paper's P_c combined."""
    md = []
    if combined:
        md += ["Combined samples on each side of the paper's P_c "
               "(random-effects pool of κ²_fit, `screening.pipelines.sweep.pool_rows`: the "
               "between-sample variance τ² enters the error; the inverse-variance mean used "
               "before, which assumes the samples agree, in brackets where it differs; "
               "scatter χ²/dof = Q/(n − 1), > 1 where the samples scatter beyond their errors, "
               "with Q's p):", "",
               "| side | samples | κ²_fit pooled ± err | scatter χ²/dof (p) | vs 0, vs 0.023² [σ] "
               "| κ² < 0 form fits best |", "|---|---|---|---|---|---|"]
        keys = ("kappa2_fit_mean", "kappa2_fit_mean_err", "kappa2_fit_ivw_mean", "kappa2_fit_ivw_err")
        md += [f"| {c['side']} | {c['samples']} | {c['kappa2_fit_mean']:.2e} ± "
               f"{c['kappa2_fit_mean_err']:.1e}{_old(*(c[k] for k in keys))}"
               f" | {_fmt(c['scatter_chi2_dof'], '.2f')} ({_fmt(c['p_heterogeneity'], '.2g')}) | "
               f"{c['z_zero']:+.1f}, {c['z_paper']:+.1f} | {c['localised_best']} of "
               f"{c['samples']} |" for c in combined]
        md += [""]
    return md


def _pressure_lines(pools) -> list[str]:
    """The samples at each pressure with more than one pooled."""
    pools = [p for p in pools if p.samples > 1 and p.kappa2_fit is not None]
    if not pools:
        return []
    md = ["Samples at one pressure pooled (`screening.pipelines.sweep.per_pressure`: random "
          "effects over the samples' κ², Cochran's Q p for whether they agree):", "",
          "| P | samples | κ²_fit pooled ± err | Q p (fit) | κ²_dipole pooled ± err | Q p (dipole) |",
          "|---|---|---|---|---|---|"]
    for p in pools:
        f, d = p.kappa2_fit, p.kappa2_dipole
        md.append(f"| {p.pressure_target:g} | {p.samples} | {f.value:.2e} ± {f.err:.1e}"
                  f"{_old(f.value, f.err, f.mean_fixed, f.err_within)} | {f.p_heterogeneity:.2g} | "
                  + (f"{d.value:.2e} ± {d.err:.1e}{_old(d.value, d.err, d.mean_fixed, d.err_within)} | "
                     f"{d.p_heterogeneity:.2g} |" if d else "— | — |"))
    return md + [""]


def _transition_lines(trans) -> list[str]:
    """P_c against the paper's."""
    md = []
    if trans:
        pc = trans["p_c"]
        md += ["## Transition", "",
               (f"P_c = {pc:.3g}, 68 % interval [{trans['p_c_low']:.3g}, "
                f"{trans['p_c_high']:.3g}] ({trans['method']}); κ of the anomalous phase "
                f"{trans['kappa_anomalous']:.3g}" if pc is not None else
                "No step within the sampled pressures: no pressure was judged screened "
                "(`p_c` null)."), "",
               f"Paper (N = {PAPER['n']}, r_out = {PAPER['r_out']:g}): P_c = "
               f"{PAPER['p_c']} ± {PAPER['p_c_err']}, κ = {PAPER['kappa']} at P = "
               f"{PAPER['kappa_pressure']}.", ""]
    return md


def _figure_lines(root, figures) -> list[str]:
    """Links to the figures (``.png``), relative to the sweep folder."""
    md = []
    if figures:
        md += ["## Figures", ""] + [f"![]({Path(p).relative_to(root)})" for p in figures
                                    if p.endswith(".png")] + [""]
    return md

if __name__ == "__main__":
    report(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results/sweep_N45000")
