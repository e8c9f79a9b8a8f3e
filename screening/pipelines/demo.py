"""The main job: the whole pipeline on a small live system, and the physics on a
shipped large run.

``screening demo`` does three things and says which result comes from which:

1. **live** — a small system (default N = 2000 at P = 20 and P = 1) is packed,
   inflated and analysed on this machine (LAMMPS, κ by fit and by dipoles, FE
   cross-check): it shows the pipeline works here.  At this size (r_out ≈ 27) a
   screened response cannot be resolved (κ r_out ≪ 3), so both pressures are expected
   to look elastic.
2. **large** — a run of N >= 45 000 disks at a high and a low pressure made with this
   package and shipped with it (``screening/data/large_*.npz``: positions before
   inflation and displacements, float32) is analysed afresh.
3. **sweep** — the committed table of the measured pressure sweep
   (``screening/data/sweep_*.json``) gives κ against ln(1/P) and P_c.

Output (in the folder it names): the five figures (PNG and PDF), ``summary.json`` and
``summary.txt``.
"""

from __future__ import annotations

import json
import time
from importlib import resources
from pathlib import Path

import numpy as np

from screening.provenance import versions, write_json, write_text

__all__ = ["shipped_large_runs", "shipped_sweep", "load_shipped_run", "demo", "summary_text"]


def _data_dir():
    return Path(str(resources.files("screening") / "data"))


def shipped_large_runs():
    """Paths of the shipped large inflation runs, highest pressure first."""
    files = sorted(_data_dir().glob("large_*.npz"))

    def pressure(f):
        with np.load(f) as z:
            return float(z["pressure_target"])

    return sorted(files, key=pressure, reverse=True)


def shipped_sweep():
    """The shipped measured sweep table (dict with ``rows``), or None."""
    files = sorted(_data_dir().glob("sweep_*.json"))
    return json.loads(files[-1].read_text()) if files else None


def load_shipped_run(path):
    """A shipped large run as (data, scalars): ``data`` as :func:`screening.pipelines.sweep.results.analyse`
    takes it (positions [length], ``r_in``, ``r_out``, ``d0``); ``scalars`` the run's
    pressure, φ, Z, N and seed."""
    with np.load(path) as z:
        x = z["x_before"].astype(float)
        data = {"x_before": x, "x_after": x + z["d"].astype(float)}
        scalars = {k: float(z[k]) for k in ("r_in", "r_out", "d0", "pressure_target",
                                             "pressure", "pressure_wall", "phi", "z",
                                             "n_rattlers", "n", "seed")}
    data.update(r_in=scalars["r_in"], r_out=scalars["r_out"], d0=scalars["d0"])
    return data, scalars


def _large(root, bootstrap, say) -> list[dict]:
    """The shipped large runs analysed afresh into ``root`` (a sweep-like folder); their rows."""
    from screening.pipelines.sweep.results import analyse, collect, table_row
    from screening.pipelines.sweep.task import task_dir

    rows = []
    for f in shipped_large_runs():
        data, sc = load_shipped_run(f)
        p = sc["pressure_target"]
        say(f"[demo] large: analysing shipped N={int(sc['n'])} at P={p:g} ({f.name})")
        folder = task_dir(root, p, 0)
        folder.mkdir(parents=True, exist_ok=True)
        k = analyse(data, folder, bootstrap, True, int(sc["seed"]),
                    {"pressure_target": p, "sample": 0, "seed": int(sc["seed"])})
        row = table_row(int(sc["n"]), p, 0, int(sc["seed"]), sc, k)
        row["source"] = f"shipped run {f.name}"
        write_json(folder / "result.json", row)
        rows.append(row)
    if rows:
        write_json(root / "sweep.json", {"system": {"n": rows[0]["n"]}, "source": "shipped large runs"})
        collect(root)
    return rows


def _ends(rows, root):
    """The (label, task folder) of the highest and the lowest pressure of ``rows``."""
    from screening.pipelines.sweep.task import task_dir

    ends = [rows[0]] + ([rows[-1]] if len(rows) > 1 else [])
    return [(f"N={r['n']}, P = {r['pressure_target']:g}", task_dir(root, r["pressure_target"], 0))
            for r in ends]


def _figures(out, live_rows, large_rows):
    """The five figures (PNG and PDF) into ``out/figures``; returns the summary's
    ``figures`` and ``transition`` blocks."""
    from screening.pipelines.figures import fig1_maps, fig2_profiles, fig3_kappa, fig4_dipole, fig5_sketch
    from screening.pipelines.transition import transition

    if large_rows:
        picks, fig_source = _ends(large_rows, out / "large"), "large"
    else:
        picks, fig_source = _ends(live_rows, out / "live"), "live (no shipped large run found)"
    sweep = shipped_sweep()
    if sweep and sweep.get("rows"):
        kappa_rows, kappa_source = sweep["rows"], "shipped measured sweep"
    else:
        kappa_rows, kappa_source = large_rows + live_rows, "large + live runs (no shipped sweep found)"
    trans = transition(kappa_rows) if len({r["pressure_target"] for r in kappa_rows}) > 1 else {}
    figs, paths = out / "figures", []
    for fmt in ("png", "pdf"):
        paths += [fig1_maps(picks, figs / f"fig1_maps.{fmt}"),
                  fig2_profiles(picks, figs / f"fig2_profiles.{fmt}"),
                  fig3_kappa(kappa_rows, trans, figs / f"fig3_kappa.{fmt}"),
                  fig4_dipole(picks[-1][1], figs / f"fig4_dipole.{fmt}"),
                  fig5_sketch(kappa_rows, trans, figs / f"fig5_sketch.{fmt}")]
    figures = {"files": [str(p) for p in paths],
               "fig1_fig2_fig4_from": fig_source, "fig3_fig5_from": kappa_source}
    return figures, {**trans, "source": kappa_source}


def demo(out="demo-output", n_live=2000, live_pressures=(20.0, 1.0), bootstrap=200,
         progress=None):
    """Run the demo into folder ``out``; returns the summary dict."""
    from screening.pipelines.sweep.run import run_sweep
    from screening.pipelines.sweep.spec import SweepSpec

    say = progress or (lambda m: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    summary = {"versions": versions(), "folder": str(out)}

    say(f"[demo] live: N={n_live} at P={list(live_pressures)} (pack, inflate, kappa, FE check)")
    live = run_sweep(SweepSpec(n=n_live, pressures=tuple(live_pressures), bootstrap=bootstrap),
                     out / "live", progress=say)
    summary["live"] = {"source": "computed now on this machine", "rows": live["rows"],
                       "seconds": time.perf_counter() - t0}
    t1 = time.perf_counter()
    large_rows = _large(out / "large", bootstrap, say)
    summary["large"] = {"source": "shipped runs made with this package, analysed now",
                        "rows": large_rows, "seconds": time.perf_counter() - t1}
    summary["figures"], summary["transition"] = _figures(out, live["rows"], large_rows)
    summary["seconds"] = time.perf_counter() - t0
    write_json(out / "summary.json", summary)
    write_text(out / "summary.txt", summary_text(summary))
    return summary


def summary_text(s):
    """Readable summary of :func:`demo`'s result."""
    def row(r):
        k = "-" if r["kappa"] is None else f"{r['kappa']:.4g}"
        return (f"  N={r['n']:>6} P={r['pressure_target']:<7g} (virial {r['pressure']:.4g}, "
                f"phi {r['phi']:.4f}): {r['model']:<17} kappa={k:<8} "
                f"kappa2 fit {r['kappa2_fit']:.3g} ± {r['kappa2_fit_err']:.2g}, dipole "
                f"{r['kappa2_dipole']:.3g} ± {r['kappa2_dipole_err']:.2g}; "
                f"chi2/dof Eq.1 {r['chi2_dof_elastic']:.3g}, screened "
                f"{r['chi2_dof_screened']:.3g}, localised {r['chi2_dof_localised']:.3g}")

    lines = [f"screening demo ({s['versions']['screening']}), {s['seconds']:.0f} s", "",
             f"live ({s['live']['source']}, {s['live']['seconds']:.0f} s):"]
    lines += [row(r) for r in s["live"]["rows"]]
    lines += ["", f"large ({s['large']['source']}):"]
    lines += [row(r) for r in s["large"]["rows"]] or ["  none shipped"]
    t = s["transition"]
    lines += ["", f"transition ({t.get('source')}):"]
    if t.get("p_c"):
        lines.append(f"  P_c = {t['p_c']:.4g} [{t['p_c_low']:.4g}, {t['p_c_high']:.4g}] (68 %), "
                     f"kappa_anomalous = {t['kappa_anomalous']:.4g}")
    else:
        lines.append("  no step within the sampled pressures")
    lines += ["", f"figures: fig1/fig2/fig4 from {s['figures']['fig1_fig2_fig4_from']}, "
                  f"fig3/fig5 from {s['figures']['fig3_fig5_from']}"]
    lines += [f"  {p}" for p in s["figures"]["files"] if p.endswith(".png")]
    return "\n".join(lines) + "\n"
