"""The protocol experiment: do the inflation protocols change the verdict?

The same packings are inflated by each protocol of :mod:`screening.particles.inflation`
(``staged-fire``, ``step-fire``, ``step-damped``, ``step-damped`` in a 5× stiffer wall)
and every inflation is analysed by the same κ estimator (the sweep's
:func:`screening.pipelines.sweep.analyse`: Eq. 1, Eq. 2, κ² < 0, the compliant elastic family,
the graded and two-zone elastic null models).  Groups of runs (:data:`GROUPS`):

``ablation-45k-P0.1``
    N = 45 000 (r_out = 129) at P = 0.1, the measured sweep's own packing: the
    step-fire and step-damped inflations that the targets of
    ``benchmarks/bench_particles.py`` made of it, analysed as they were run (their
    parameters, e.g. the step-damped time step, are in each run file); and step-damped
    again with today's defaults (dt 1e-3, hand-over on the current pressure).
``ablation-5k-P0.4`` / ``ablation-5k-P20``
    N = 5000 (r_out = 43), three seeds at P = 0.4, one at P = 20, every protocol.
``amplitude-5k-P0.4``
    N = 5000, P = 0.4: step-damped at 5 % against 25 % (the latter from the ablation).
``paper-80k-P0.4``
    The paper's scene, N = 80 000 (r_out = 172, r_c = 5) at P = 0.4 (the paper: 0.394),
    seeds 1-3 (seed 1 is the packing of the N = 80 000 target of ``bench_particles.py``,
    copied into this script's work folder): step-damped, then step-fire.  Hours each
    here; the damped runs checkpoint and resume.
``paper-80k-P29.35``
    The paper's scene at its high pressure P = 29.35, seed 1: step-damped, step-fire.
``amplitude-20k-P0.4``
    N = 20 000, P = 0.4: one FIRE step of 5 % against 25 % (from ``size-20k-P0.4``), on
    the same packings.  FIRE, because the damped protocol does not come to rest at this
    pressure and size (see the in-flight table of the report).
``size-45k-P0.4``
    N = 45 000 (r_out = 129) at P = 0.4, seeds 1-3: step-fire, staged-fire.
``ablation-45k-P0.4``
    The same packings, every protocol (the step-fire and staged-fire runs are those of
    ``size-45k-P0.4``).  The damped runs do not come to rest within a session; their
    checkpoints are analysed as they are and after a FIRE relaxation (``inflight``,
    ``rest``).
``ablation-45k-P20``
    N = 45 000 at P = 20, seed 1: step-fire, step-damped, staged-fire.
``amplitude-45k-P0.4``
    N = 45 000, P = 0.4: one step of 5 % against 25 % (from ``size-45k-P0.4`` and
    ``ablation-45k-P0.4``), relaxed by FIRE and by the group's dynamics.
``size-20k-P0.4``
    N = 20 000 (r_out = 86) at P = 0.4, seeds 1-3: step-fire, step-damped, staged-fire.
    The smallest size of the size series, and the smallest at which κ = 0.023 is
    κ r_out = 2, far enough from κ r_out = 1 to separate Eq. 2 from Eq. 1.
``trend-20k-P0.4``
    N = 20 000, P = 0.4, seeds 4-11: step-damped, for the damped protocol's size trend
    (with the seeds 1-3 of ``size-20k-P0.4``).

Each finished run writes a small JSON under ``benchmarks/results/protocols/runs/``
(the run's parameters, cost, pressures, the κ table row, the binned profile); a rerun
skips it, and a killed run resumes from its folder under ``$SCREENING_PROTOCOLS_WORK``
(default ``/tmp/screening-protocols``).  ``report`` rewrites ``report.md`` and the
profile overlay figure from the JSON files alone.

Usage::

    python benchmarks/protocols.py run [GROUP ...] [--seed S,...] [--protocol NAME,...]   # default: all
    python benchmarks/protocols.py report
    python benchmarks/protocols.py figures   # Fig. 1 / 2 from the work folders, then report
    python benchmarks/protocols.py inflight  # analyse the unfinished damped runs' checkpoints, then report
    python benchmarks/protocols.py rest [RUN ...]  # FIRE from those checkpoints to rest, analysed
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from screening.errors import ParameterError
from screening.particles.inflation import InflateParams, inflate
from screening.analysis.kappa import read_inflation
from screening.particles.packing import PackParams, pack
from screening.provenance import machine, versions, write_json, write_npz, write_text
from screening.pipelines.sweep import analyse, table_row

ROOT = Path(__file__).resolve().parent
OUT = ROOT / "results" / "protocols"
WORK = Path(os.environ.get("SCREENING_PROTOCOLS_WORK", "/tmp/screening-protocols"))
KN = 2e5
KAPPA_PAPER = 0.023

# (protocol, kn_wall factor, by)
ALL = [("staged-fire", 1, 0.25), ("step-fire", 1, 0.25), ("step-damped", 1, 0.25), ("step-damped", 5, 0.25)]
GROUPS = {
    "ablation-45k-P0.1": [(45000, 0.1, 0, (*p, "bench")) for p in [ALL[1], ALL[2]]] + [(45000, 0.1, 0, ALL[2])],
    "ablation-5k-P0.4": [(5000, 0.4, seed, p) for seed in (1, 2, 3) for p in ALL],
    "ablation-5k-P20": [(5000, 20.0, 1, p) for p in ALL[:3]],
    "amplitude-5k-P0.4": [(5000, 0.4, seed, ("step-damped", 1, 0.05)) for seed in (1, 2, 3)],
    "paper-80k-P0.4": [(80000, 0.4, seed, p) for seed in (1, 2, 3) for p in [ALL[2], ALL[1]]],
    "paper-80k-P29.35": [(80000, 29.35, 1, p) for p in [ALL[2], ALL[1]]],
    "amplitude-20k-P0.4": [(20000, 0.4, seed, ("step-fire", 1, 0.05)) for seed in (1, 2, 3)],
    "size-45k-P0.4": [(45000, 0.4, seed, p) for seed in (1, 2, 3) for p in [ALL[1], ALL[0]]],
    "ablation-45k-P0.4": [(45000, 0.4, seed, p) for seed in (1, 2, 3) for p in ALL],
    "ablation-45k-P20": [(45000, 20.0, 1, p) for p in [ALL[1], ALL[2], ALL[0]]],
    "amplitude-45k-P0.4": [(45000, 0.4, seed, (protocol, 1, 0.05)) for seed in (1, 2, 3)
                           for protocol in ("step-fire", "step-damped")],
    "size-20k-P0.4": [(20000, 0.4, seed, p) for seed in (1, 2, 3) for p in [ALL[1], ALL[2], ALL[0]]],
    "trend-20k-P0.4": [(20000, 0.4, seed, ALL[2]) for seed in range(4, 12)],
}


_SMALL = ("At r_out = 43 the paper's kappa = 0.023 is kappa r_out = 1: Eq. 2 lies within 2 % of Eq. 1 "
          "(figure), and the kappa2 errors here (~1e-3) exceed kappa2 = 5.3e-4, so these runs test whether the "
          "protocol changes the profile and the pressure, not whether kappa = 0.023.")
#: groups whose figures are drawn: the profile overlay (report) and Fig. 1/2 (figures)
FIGURES = ("ablation-5k-P0.4", "size-20k-P0.4", "ablation-45k-P0.4", "ablation-45k-P20", "paper-80k-P0.4",
           "paper-80k-P29.35")
NOTES = {
    "ablation-5k-P0.4": _SMALL,
    "ablation-5k-P20": _SMALL,
    "amplitude-5k-P0.4": _SMALL,
    "ablation-45k-P0.1": "Analysed as the particle benchmark ran them: the step-damped run used dt = 2e-3 "
                         "and a hand-over threshold on the packing's pressure (before the dt study chose 1e-3 "
                         "and the threshold was made to follow the current pressure).",
}


def run_key(n, pressure, seed, protocol, kw, by, source=None):
    return f"n{n}_p{pressure:g}_s{seed}_{protocol}_kw{kw:g}_by{by:g}" + (f"_{source}" if source else "")


def _log(msg):
    print(f"[protocols {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def _packing(n, pressure, seed) -> Path:
    """The packing folder of (n, pressure, seed): the sweep's own N = 45 000 packing for
    seed 0, else a fresh ``screening pack``."""
    if seed == 0:
        sys.path.insert(0, str(ROOT))
        import bench_particles

        return bench_particles.sweep_packing(n, pressure)[0]
    folder = WORK / f"pack_n{n}_p{pressure:g}_s{seed}"
    pack(PackParams(n=n, pressure=pressure, seed=seed), folder, progress=None)
    return folder


def _inflation_folder(src: Path, key: str, protocol: str, by: float, kw: float, source=None) -> Path:
    # the targets of bench_particles.py ran these two on the sweep's packing
    if source == "bench" and protocol == "step-fire":
        return src
    if source == "bench" and protocol == "step-damped":
        return src.parent / "damped_N45000_P0.1"
    folder = WORK / key
    if not (folder / "packing.npz").exists():
        folder.mkdir(parents=True, exist_ok=True)
        for name in ("run.json", "packing.npz", "packing.json"):
            if (src / name).exists():
                shutil.copy(src / name, folder / name)
    return folder


def run_one(n, pressure, seed, spec) -> dict:
    protocol, kw, by, *source = spec
    key = run_key(n, pressure, seed, *spec)
    out = OUT / "runs" / f"{key}.json"
    if out.exists():
        return json.loads(out.read_text())
    _log(f"{key}: start")
    src = _packing(n, pressure, seed)
    folder = _inflation_folder(src, key, protocol, by, kw, *source)
    ip = InflateParams(by=by, protocol=protocol, kn_wall=None if kw == 1 else kw * KN).validated()
    if source:  # analysed as the benchmark ran it
        inf = json.loads((folder / "inflation.json").read_text())
        if inf["inflation_parameters"].get("protocol", "step-fire") != protocol:
            raise RuntimeError(f"{folder} holds a {inf['inflation_parameters']} inflation, not {protocol}")
    else:
        inf = inflate(folder, ip, progress=_log if n >= 20000 else None)
    t = time.perf_counter()
    k, excluded = _analyse(folder, folder, seed, key)
    summary = json.loads((src / "packing.json").read_text()) if (src / "packing.json").exists() else \
        {"pressure": inf["pressure_before"], "pressure_wall": None, "phi": None, "z": None}
    row = table_row(n, pressure, 0, seed, summary, k)
    rec = {"key": key, "n": n, "pressure_target": pressure, "seed": seed, "protocol": protocol,
           "inflation_parameters": json.loads((folder / "inflation.json").read_text())["inflation_parameters"],
           "rattlers_after": _rattlers(folder), "rattlers_excluded": excluded,
           "kn_wall_factor": kw, "by": by, "handover": ip.handover if protocol == "step-damped" else None,
           "pressure_before": inf["pressure_before"], "pressure_after": inf["pressure_after"],
           "inflation_wall_s": inf["wall_time_s"], "inflation_evaluations": inf["force_evaluations"],
           "damped_steps": inf.get("damped_steps"), "engine": inf.get("engine"),
           "analysis_s": time.perf_counter() - t, "row": row,
           "profile": {m: k["profile"][m] for m in ("r", "d_r", "d_r_err", "count")},
           "r_in": k["r_in"], "r_out": k["r_out"], "d0": k["d0"],
           "machine": machine(), "loadavg": list(os.getloadavg()), "versions": versions()}
    write_json(out, rec)
    _log(f"{key}: {row['model']} kappa2 fit {row['kappa2_fit']:.3g} dipole {row['kappa2_dipole']:.3g}, "
         f"P {inf['pressure_before']:.3g} -> {inf['pressure_after']:.3g}, {inf['wall_time_s']:.0f} s")
    return rec


def _rattlers(folder) -> float:
    """Fraction of rattlers (fewer than 3 contacts) after the inflation."""
    from screening.particles import contacts as C
    from screening.particles.inflation import load_inflation

    z = load_inflation(folder)
    c = C.contacts(z["x_after"], z["radius"], float(z["r_out"]), float(z["r_c_after"]), float(z["kn"]),
                   float(z["kn_wall"]))
    return float(np.mean(C.rattlers(len(z["radius"]), c)))


def _records():
    return [json.loads(p.read_text()) for p in sorted((OUT / "runs").glob("*.json"))]


def _fmt(v, spec=".3g"):
    return "-" if v is None else format(v, spec)


def _pm(row, name, spec=".3g"):
    """``row[name] ± row[name_err]`` of a κ table row."""
    return f"{_fmt(row.get(name), spec)} ± {_fmt(row.get(f'{name}_err'), '.2g')}"


def _two_zone(row, spec=".3g"):
    """The two-zone core radius ± error, with its calibrated p against Eq. 1."""
    return f"{_pm(row, 'r_p_two_zone', spec)} (p {_fmt(row.get('p_two_zone'), '.2g')})"


def report():
    recs = _records()
    lines = ["# The protocol experiment", "",
             "Generated by `benchmarks/protocols.py report` from the run files in `runs/` (one per "
             "inflation). The same packings inflated by each protocol, every inflation analysed by the "
             "same estimator (`screening.pipelines.sweep.analyse`, 200 sector-bootstrap replicates). Verdict: the "
             "estimator's selected model; kappa2 by the profile fit and by the dipole integral (± 1 sigma "
             "bootstrap); chi2/dof of every model against the nominal bin errors (the verdict uses the "
             "calibrated null-world bootstrap test instead); r_p the two-zone core radius (± 1 sigma) and "
             "the calibrated p of the two-zone model against Eq. 1 (a core is significant for p < 0.01); "
             "rattlers (fewer than 3 "
             "contacts after the inflation) are left out of the analysis, except where marked (kept): there "
             "the inflation unjammed whole radial bins. Cost: the inflation's "
             "wall time on this 2-core machine under the load noted in each run file (shared with other "
             "jobs).", ""]
    for group, runs in GROUPS.items():
        keys = {run_key(n, p, s, *spec) for n, p, s, spec in runs}
        rows = [r for r in recs if r["key"] in keys]
        lines += [f"## {group}", "", f"{len(rows)} of {len(keys)} runs finished.", ""]
        if group in NOTES:
            lines += [NOTES[group], ""]
        if not rows:
            continue
        lines += ["| seed | protocol | dt | kn_wall/kn | by | verdict | kappa2 fit | kappa2 dipole | chi2/dof elastic | "
                  "compliant | screened | localised | graded power | two-zone | r_p (p vs Eq. 1) | P before | P after | "
                  "rattlers after | inflation [s] | evaluations |", "|" + "---|" * 20]
        for r in sorted(rows, key=lambda r: (r["seed"], r["key"])):
            w = r["row"]
            lines.append(
                f"| {r['seed']} | {r['protocol']} | {_fmt(r['inflation_parameters'].get('dt'), 'g')} | "
                f"{r['kn_wall_factor']:g} | {r['by']:g} | {w['model']} | "
                f"{_pm(w, 'kappa2_fit')} | {_pm(w, 'kappa2_dipole')} | "
                f"{_fmt(w.get('chi2_dof_elastic'))} | {_fmt(w.get('chi2_dof_elastic_compliant'))} | "
                f"{_fmt(w.get('chi2_dof_screened'))} | {_fmt(w.get('chi2_dof_localised'))} | "
                f"{_fmt(w.get('chi2_dof_graded_power'))} | {_fmt(w.get('chi2_dof_two_zone'))} | "
                f"{_two_zone(w)} | {r['pressure_before']:.3g} | {r['pressure_after']:.3g} | "
                f"{_fmt(r.get('rattlers_after'), '.1%')}{'' if r.get('rattlers_excluded', True) else ' (kept)'} | "
                f"{r['inflation_wall_s']:.0f} | {r['inflation_evaluations']} |")
        lines.append("")
    lines += _size_series(recs)
    lines += _amplitude_lines(recs)
    lines += _damped_lines(recs)
    lines += _inflight_lines(recs)
    lines += _packing_lines()
    done = {r["key"] for r in recs}
    pending = [k for n, p, s, spec in _group_runs() if (k := run_key(n, p, s, *spec)) not in done]
    lines += ["## Not yet run", "", "Runs of the groups above without a result file: " +
              (", ".join(pending) if pending else "none") + ".", ""]
    for group in FIGURES:
        fig = _figure(recs, group)
        if fig:
            lines += [f"![d_r(r)/d0 of every protocol, {group}]({fig.name})", ""]
    for name in sorted(p.name for p in OUT.glob("fig[12]_*.png")):
        lines += [f"![{name}]({name})", ""]
    write_text(OUT / "report.md", "\n".join(lines))
    return OUT / "report.md"


def paper_delta_chi2(rec) -> float:
    """χ² of the binned profile under Eq. 2 at the paper's κ minus χ² under Eq. 1 (each
    with its amplitude fitted), over χ²/dof of Eq. 1: how much worse the paper's κ fits,
    in units of the Eq. 1 misfit (so understated bin errors do not inflate it).  A direct
    comparison that stays valid past the first resonance, where a Gaussian error on κ²
    does not."""
    from screening.analysis.kappa.graded_block import chi2_fixed_shapes
    from screening.continuum.theory import radial_displacement

    pr = rec["profile"]
    r, y, e = (np.asarray(pr[m], float) for m in ("r", "d_r", "d_r_err"))
    shapes = np.array([radial_displacement(r, rec["r_in"], rec["r_out"], 1.0, k2) for k2 in (0.0, KAPPA_PAPER ** 2)])
    elastic, paper = chi2_fixed_shapes(shapes, y[None], e[None])[0]
    return (paper - elastic) / (elastic / (len(r) - 1))


def _size_series(recs) -> list[str]:
    """κ² against the container size at P = 0.4 (25 % amplitude, kn_wall = kn): the seed
    mean per (N, protocol), its 95 % bound, and how far the paper's κ lies from it."""
    from screening.continuum.theory import resonances

    sel = [r for r in recs if r["pressure_target"] == 0.4 and r["by"] == 0.25 and r["kn_wall_factor"] == 1
           and not r["key"].endswith("_bench")]
    if not sel:
        return []
    lines = ["## Size series at P = 0.4", "",
             "Seed mean of kappa2 (fit and dipole) per size and protocol, with the error of the mean "
             "(the per-run bootstrap errors combined). If kappa were a material length, kappa2 would not "
             "depend on r_out; if the paper's kappa were the first resonance of the annulus, it would "
             "follow kappa_1 = (first Dirichlet resonance of the radial operator) ~ 3.83 / r_out. "
             "'paper at' is (0.023^2 - mean) / error: how many errors the paper's kappa2 = 5.3e-4 lies "
             "above the measured mean. kappa bound: sqrt of the 95 % upper bound on kappa2 (mean + 1.96 "
             "error). Delta chi2: `paper_delta_chi2` per run, > 0 where the paper's kappa fits worse "
             "than Eq. 1 (~ the square of a significance, in units of the Eq. 1 misfit).", "",
             "| N | r_out | protocol | seeds | kappa2 fit | kappa2 dipole | paper at (fit) | paper at (dipole) | "
             "kappa bound (fit) | kappa_1 | Delta chi2 paper kappa | two-zone r_p (p vs Eq. 1) |", "|" + "---|" * 12]
    for n, protocol in sorted({(r["n"], r["protocol"]) for r in sel}):
        rs = [r for r in sel if (r["n"], r["protocol"]) == (n, protocol)]
        (mf, ef), (md, ed) = (_mean([r["row"] for r in rs], name) for name in ("kappa2_fit", "kappa2_dipole"))
        bound = mf + 1.96 * ef
        k1 = resonances(rs[0]["r_in"], rs[0]["r_out"], 1)[0]
        rp = [(r["row"]["r_p_two_zone"], r["row"]["p_two_zone"]) for r in rs
              if r["row"].get("r_p_two_zone") is not None]
        lines.append(
            f"| {n} | {rs[0]['r_out']:.1f} | {protocol} | {len(rs)} | {mf:.3g} ± {ef:.2g} | {md:.3g} ± {ed:.2g} | "
            f"{(KAPPA_PAPER ** 2 - mf) / ef:.1f} | {(KAPPA_PAPER ** 2 - md) / ed:.1f} | "
            f"{np.sqrt(bound) if bound > 0 else 0:.3g} | {k1:.4f} | "
            f"{', '.join(f'{paper_delta_chi2(r):.3g}' for r in rs)} | "
            f"{', '.join(f'{x:.0f} (p {q:.2g})' for x, q in rp)} |")
    return lines + [""]


def _amplitude_lines(recs) -> list[str]:
    """5 % against 25 % on the same packings (same protocol, kn_wall = kn): the test of a
    plastic core whose size follows the perturbation's (two-zone r_p), beside κ²."""
    runs = {(r["n"], r["pressure_target"], r["seed"], r["protocol"], r["by"]): r
            for r in recs + _rested_runs({r["key"] for r in recs})
            if r["kn_wall_factor"] == 1 and not r["key"].endswith("_bench")}
    pairs = sorted(k[:4] for k in runs if k[4] == 0.05 and (*k[:4], 0.25) in runs)
    if not pairs:
        return []
    lines = ["## Amplitude: 5 % against 25 % on the same packings", "",
             "A plastic core of the perturbation's own size (the competing picture) would give an r_p "
             "that grows with the amplitude, and a significant two-zone model (p < 0.01). A damped run "
             "stopped before rest enters with its last checkpoint relaxed by FIRE (`rest`; marked *).", "",
             "| N | P | seed | protocol | kappa2 fit 5 % | kappa2 fit 25 % | r_p 5 % (p) | r_p 25 % (p) | "
             "P after 5 % | P after 25 % |", "|" + "---|" * 10]
    for n, p, seed, protocol in pairs:
        a, b = (runs[(n, p, seed, protocol, by)] for by in (0.05, 0.25))
        lines.append(f"| {n} | {p:g} | {seed} | {protocol} | {_pm(a['row'], 'kappa2_fit')}{a.get('mark', '')} | "
                     f"{_pm(b['row'], 'kappa2_fit')}{b.get('mark', '')} | {_two_zone(a['row'], '.0f')} | "
                     f"{_two_zone(b['row'], '.0f')} | {a['pressure_after']:.3g} | {b['pressure_after']:.3g} |")
    return lines + [""]


def _group_runs() -> list[tuple]:
    """Every run ``(n, pressure, seed, spec)`` of :data:`GROUPS` once, in group order
    (groups share runs)."""
    return list(dict.fromkeys(x for runs in GROUPS.values() for x in runs))


def _rested_runs(done) -> list[dict]:
    """The damped runs of :data:`GROUPS` not among the finished keys ``done`` whose last
    in-flight entry has a FIRE rest, shaped like run records (the rest's field and
    pressure, ``mark`` "*")."""
    rec = _inflight_record()
    out = []
    for n, p, seed, spec in _group_runs():
        key = run_key(n, p, seed, *spec)
        entries = rec.get(key)
        if entries and "rest" in entries[-1] and key not in done:
            r = entries[-1]["rest"]
            out.append({"n": n, "pressure_target": p, "seed": seed, "protocol": spec[0], "kn_wall_factor": spec[1],
                        "by": spec[2], "key": key, "row": r["row"], "pressure_after": r["pressure"], "mark": "*"})
    return out


def _inflight_record() -> dict:
    """``inflight.json``: run key → its in-flight entries ({} before the first)."""
    path = OUT / "inflight.json"
    return json.loads(path.read_text()) if path.exists() else {}


def _mean(rows, name="kappa2_fit"):
    """Seed mean of a κ-table column with its error (the per-run errors combined)."""
    v = np.array([r[name] for r in rows])
    return v.mean(), np.sqrt(np.sum(np.array([r[f"{name}_err"] for r in rows]) ** 2)) / len(rows)


def _damped_lines(recs) -> list[str]:
    """The group's damped dynamics against one FIRE step on the same packings (P = 0.4,
    25 %, kn_wall = kn): the unfinished damped runs' last snapshot and its FIRE rest
    (``inflight.json``) beside the step-fire run, then the seed means per N."""
    from screening.continuum.theory import resonances

    flight = _inflight_record()
    fire = {(r["n"], r["seed"]): r for r in recs if r["protocol"] == "step-fire" and r["by"] == 0.25
            and r["kn_wall_factor"] == 1 and r["pressure_target"] == 0.4 and not r["key"].endswith("_bench")}
    pairs = []
    for (n, seed), f in sorted(fire.items()):
        e = (flight.get(run_key(n, 0.4, seed, "step-damped", 1, 0.25)) or [{}])[-1]
        if "snapshot" in e:
            pairs.append((n, seed, f, e))
    if not pairs:
        return []
    lines = ["## The group's dynamics against one FIRE step (P = 0.4, same packings)", "",
             "One step of 25 % on the same packing, relaxed by FIRE (step-fire, at rest) or by the group's "
             "underdamped dynamics (step-damped, which does not come to rest here: its last checkpoint, "
             "analysed as it is and after FIRE from it to max|F| < 1e-6). Delta chi2 paper as above "
             "(< 0: the paper's kappa = 0.023 fits better than Eq. 1).", "",
             "| N | seed | step-fire kappa2 fit | P after | Delta chi2 | damped step | P | kappa2 fit (snapshot) | "
             "Delta chi2 | P at rest | kappa2 fit (then FIRE) | Delta chi2 |", "|" + "---|" * 12]
    for n, seed, f, e in pairs:
        sn, rs = e["snapshot"], e.get("rest")
        lines.append(f"| {n} | {seed} | {_pm(f['row'], 'kappa2_fit')} | {f['pressure_after']:.3g} | "
                     f"{paper_delta_chi2(f):.3g} | {e['step']} | {e['pressure']:.2g} | {_pm(sn['row'], 'kappa2_fit')} | "
                     f"{sn['paper_delta_chi2']:.3g} | " + (f"{rs['pressure']:.2g} | {_pm(rs['row'], 'kappa2_fit')} | "
                                                          f"{rs['paper_delta_chi2']:.3g} |" if rs else "- | - | - |"))
    lines += ["", "Seed means (error of the mean from the per-run errors); 'differ' is (damped − FIRE) over "
              "the combined error, 'paper at' and the kappa bound as in the size series; kappa r_out of the "
              "damped mean (where it is > 0) against the first resonance kappa_1 r_out: a material length "
              "keeps kappa, a boundary resonance keeps kappa r_out.", "",
              "| N | r_out | seeds | step-fire kappa2 fit | damped kappa2 fit | damped kappa2 dipole | damped field | "
              "differ | paper at (damped: fit, dipole) | kappa bound (damped) | kappa r_out (damped) | kappa_1 r_out |",
              "|" + "---|" * 12]
    for n in sorted({p[0] for p in pairs}):
        sel = [p for p in pairs if p[0] == n]
        rest = all("rest" in e for *_, e in sel)
        fields = [e["rest" if rest else "snapshot"] for *_, e in sel]
        mf, ef = _mean([f["row"] for _, _, f, _ in sel])
        md, ed = _mean([f["row"] for f in fields])
        mdd, edd = _mean([f["row"] for f in fields], "kappa2_dipole")
        r_in, r_out = fields[0]["r_in"], fields[0]["r_out"]
        bound = md + 1.96 * ed
        lines.append(f"| {n} | {r_out:.1f} | {len(sel)} | {mf:.3g} ± {ef:.2g} | {md:.3g} ± {ed:.2g} | "
                     f"{mdd:.3g} ± {edd:.2g} | "
                     f"{'then FIRE, at rest' if rest else 'snapshot'} | {(md - mf) / np.hypot(ef, ed):.1f} | "
                     f"{(KAPPA_PAPER ** 2 - md) / ed:.1f}, {(KAPPA_PAPER ** 2 - mdd) / edd:.1f} | "
                     f"{np.sqrt(bound) if bound > 0 else 0:.3g} | "
                     + (f"{np.sqrt(md) * r_out:.2f}" if md > 0 else "-") + " | "
                     f"{resonances(r_in, r_out, 1)[0] * r_out:.2f} |")
    return lines + [""]


def _figure(recs, group="ablation-5k-P0.4"):
    """d_r(r)/d0 of every protocol (seed mean, band: ±1σ of the bins), with Eq. 1 and
    Eq. 2 at the paper's κ for this r_out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from screening.continuum.theory import radial_displacement

    keys = {run_key(n, p, s, *spec) for n, p, s, spec in GROUPS[group]}
    rows = [r for r in recs if r["key"] in keys]
    rows += _inflight_fields(keys - {r["key"] for r in rows})
    if not rows:
        return None
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for label in sorted({(r["protocol"], r["kn_wall_factor"]) for r in rows}):
        sel = [r for r in rows if (r["protocol"], r["kn_wall_factor"]) == label]
        rr = np.asarray(sel[0]["profile"]["r"])
        y = np.array([np.asarray(r["profile"]["d_r"]) / r["d0"] for r in sel])
        e = np.array([np.asarray(r["profile"]["d_r_err"]) / r["d0"] for r in sel])
        m = y.mean(axis=0)
        err = np.sqrt(np.sum(e ** 2, axis=0)) / len(sel)
        ax.plot(rr, m, "o-", ms=3, label=f"{label[0]}" + (f" kn_wall={label[1]}kn" if label[1] != 1 else "")
                + f" ({len(sel)} seeds)")
        ax.fill_between(rr, m - err, m + err, alpha=0.2)
    r_in, r_out = rows[0]["r_in"], rows[0]["r_out"]
    r = np.linspace(r_in, r_out, 300)
    ax.plot(r, radial_displacement(r, r_in, r_out, 1.0), "k--", label="Eq. 1 (elastic)")
    try:
        ax.plot(r, radial_displacement(r, r_in, r_out, 1.0, KAPPA_PAPER ** 2), "k:",
                label=f"Eq. 2, kappa = {KAPPA_PAPER}")
    except Exception:  # noqa: BLE001 - on a resonance at this r_out: no curve
        pass
    ax.axhline(0, color="0.7", lw=0.5)
    ax.set_xlabel("r"), ax.set_ylabel("d_r / d0"), ax.set_title(group)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = OUT / f"profiles_{group}.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _inflight_fields(keys) -> list[dict]:
    """The last in-flight snapshot (and its FIRE rest) of each unfinished damped run of
    ``keys``, shaped like run records for :func:`_figure`."""
    rec = _inflight_record()
    out = []
    for key in sorted(keys & set(rec)):
        e = rec[key][-1]
        for name, label in (("snapshot", "step-damped, not at rest"), ("rest", "step-damped, then FIRE")):
            if name in e:
                out.append({**e[name], "protocol": label, "kn_wall_factor": e["kn_wall_factor"]})
    return out


def paper_figures(groups=FIGURES) -> list[Path]:
    """The paper's Fig. 1 (|d| maps) and Fig. 2 (d_r(r) with the fits) of the lowest seed
    of every protocol in ``groups`` whose inflation folders are under :data:`WORK`
    (which hold the maps; the run files do not)."""
    from screening.pipelines.figures import fig1_maps, fig2_profiles

    out = []
    for group in groups:
        tasks = {}
        for n, p, s, spec in sorted(GROUPS[group], key=lambda g: g[2]):
            key = run_key(n, p, s, *spec)
            if (WORK / key / "kappa.json").exists() and spec[0] not in tasks:
                tasks[spec[0]] = (f"N = {n}, P = {p:g}, seed {s}\n{spec[0]}", WORK / key)
            elif (WORK / key / "snapshot" / "kappa.json").exists() and spec[0] not in tasks:  # in flight
                with np.load(WORK / key / "snapshot" / "inflation.npz") as z:
                    step = int(z["step"])
                tasks[spec[0]] = (f"N = {n}, P = {p:g}, seed {s}\n{spec[0]}, step {step}, not at rest",
                                  WORK / key / "snapshot")
        if tasks:
            out += [fig1_maps(list(tasks.values()), OUT / f"fig1_{group}.png"),
                    fig2_profiles(list(tasks.values()), OUT / f"fig2_{group}.png")]
    return out


def _analyse(folder, source, seed, log_key):
    """``analyse`` of an inflation ``source`` (folder or ``.npz``) into ``folder``, with
    the rattlers left out; where that leaves radial bins without a load-bearing disk (an
    inflation that unjammed a region) all disks are analysed instead.  Returns the κ
    estimate and whether rattlers were excluded."""
    try:
        return analyse(read_inflation(source), folder, bootstrap=200, fe_check=False, seed=seed), True
    except ParameterError as exc:
        _log(f"{log_key}: {exc}; analysing all disks, rattlers included")
        return analyse(read_inflation(source, exclude_rattlers=False), folder, bootstrap=200, fe_check=False,
                       seed=seed), False


def _field_record(out, x_before, x_after, pk, kn_wall, by, key, step) -> dict:
    """The κ analysis of the displacement ``x_after − x_before`` of the packing ``pk``
    (``packing.npz``) with its central disk inflated by ``by``, ``step`` steps of damped
    dynamics after the inflation: the arrays ``analyse`` reads are written to
    ``out/inflation.npz``, its result to ``out/kappa.json``."""
    out.mkdir(exist_ok=True)
    r_c = float(pk["r_c"])
    write_npz(out / "inflation.npz", ids=pk["ids"], x_before=x_before, x_after=x_after, radius=pk["radius"],
              r_c=r_c, r_c_after=r_c * (1 + by), r_out=float(pk["r_out"]), d0=by * r_c, kn=float(pk["kn"]),
              kn_wall=kn_wall, step=step)
    k, excluded = _analyse(out, out / "inflation.npz", int(pk["seed"]), key)
    row = table_row(len(pk["radius"]), float(pk["target_pressure"]), 0, int(pk["seed"]),
                    {"pressure": float(pk["pressure"]), "pressure_wall": None, "phi": None, "z": None}, k)
    keep = ("model", "kappa2_fit", "kappa2_fit_err", "kappa2_dipole", "kappa2_dipole_err", "chi2_dof_elastic",
            "r_p_two_zone", "r_p_two_zone_err", "p_two_zone")
    rec = {"row": {m: row[m] for m in keep}, "rattlers_excluded": excluded,
           "profile": {m: k["profile"][m] for m in ("r", "d_r", "d_r_err", "count")},
           "r_in": k["r_in"], "r_out": k["r_out"], "d0": k["d0"], "versions": versions()}
    rec["paper_delta_chi2"] = paper_delta_chi2(rec)
    return rec


def inflight() -> Path:
    """Append the state of every unfinished damped inflation under :data:`WORK` (from its
    last checkpoint, judged in numpy) to ``inflight.json``, with the κ analysis of that
    snapshot, a field not at rest: a damped run near jamming can creep for longer than a
    session, and its course is a result too."""
    from screening.particles.contacts import summary

    rec = _inflight_record()
    for folder in sorted(WORK.glob("n*_step-damped_*")):
        state = folder / "inflation_state.npz"
        if (OUT / "runs" / f"{folder.name}.json").exists() or not state.exists():
            continue
        runs = rec.get(folder.name, [])
        with np.load(state) as z, np.load(folder / "packing.npz") as pk:
            ident = json.loads(str(z["identity"]))
            if str(z["phase"]) != "damped" or (runs and runs[-1]["step"] == int(z["step"])
                                               and "snapshot" in runs[-1]):
                continue
            s = summary(z["x"], pk["radius"], float(pk["r_out"]), float(pk["r_c"]) * (1 + ident["by"]),
                        float(pk["kn"]), float(ident["kn_wall"]))
            entry = {"step": int(z["step"]), "pressure": s["pressure"], "fmax": s["fmax"],
                     "ke": 0.5 * float(np.mean(np.sum(z["v"] ** 2, axis=1))),
                     "rattlers": s["n_rattlers"] / len(pk["radius"]), "wall_time_s": float(z["wall_time_s"]),
                     "pressure_before": float(pk["pressure"]), "dt": ident["dt"], "handover": ident["handover"],
                     "kn_wall_factor": float(ident["kn_wall"]) / float(pk["kn"])}
            _log(f"{folder.name}: analysing the snapshot at step {entry['step']}")
            # the field not at rest (max|F| above), as a looser stop of the dynamics would leave it
            entry["snapshot"] = _field_record(folder / "snapshot", z["x_before"], z["x"], pk,
                                              float(ident["kn_wall"]), float(ident["by"]), folder.name,
                                              entry["step"])
        _store(folder.name, lambda runs: runs[:-1] + [entry] if runs and runs[-1]["step"] == entry["step"]
               else runs + [entry])
    return OUT / "inflight.json"


def _store(key, update) -> Path:
    """Replace ``inflight.json[key]`` by ``update(old list)``, read just before the write:
    ``inflight`` and ``rest`` may run at once."""
    rec = _inflight_record()
    rec[key] = update(rec.get(key, []))
    return write_json(OUT / "inflight.json", rec)


def rest(keys=None) -> Path:
    """FIRE from the last in-flight snapshot of each unfinished damped run (or of the runs
    ``keys``) to rest, max|F| < the packing's force tolerance, and the κ analysis of that
    state, into the snapshot's ``inflight.json`` entry (``"rest"``): does what the
    snapshot shows survive when the creep is cut short by an energy minimisation?"""
    from screening.particles.contacts import summary
    from screening.particles.inflation import relax_state

    for key, entries in sorted(_inflight_record().items()):
        e = entries[-1]
        if (keys and key not in keys) or "snapshot" not in e or "rest" in e or not (WORK / key).exists():
            continue
        folder = WORK / key
        with np.load(folder / "snapshot" / "inflation.npz") as z:
            snap = dict(z)
        if int(snap["step"]) != e["step"]:
            raise RuntimeError(f"{folder}/snapshot holds step {int(snap['step'])}, inflight.json {e['step']}")
        _log(f"{key}: FIRE from the snapshot at step {e['step']} to rest")
        relaxed = relax_state(folder, snap["x_after"], float(snap["r_c_after"]), float(snap["kn_wall"]),
                              progress=_log)
        x, wall = relaxed["x"], relaxed["wall_time_s"]
        with np.load(folder / "packing.npz") as pk:
            s = summary(x, pk["radius"], float(pk["r_out"]), float(snap["r_c_after"]), float(pk["kn"]),
                        float(snap["kn_wall"]))
            r = _field_record(folder / "snapshot_rest", snap["x_before"], x, pk, float(snap["kn_wall"]),
                              float(snap["d0"]) / float(snap["r_c"]), key, e["step"])
            n = len(pk["radius"])
        done = {**r, "from_step": e["step"], "pressure": s["pressure"], "fmax": s["fmax"],
                "rattlers": s["n_rattlers"] / n, "wall_time_s": wall,
                "evaluations": relaxed["force_evaluations"], "force_tol": relaxed["force_tol"]}
        _store(key, lambda runs: [{**f, "rest": done} if f["step"] == e["step"] else f for f in runs])
        _log(f"{key}: at rest P {s['pressure']:.3g}, kappa2 fit {r['row']['kappa2_fit']:.3g}, {wall:.0f} s")
    return OUT / "inflight.json"


def _packings() -> dict:
    """The packings of the work folder with their cost, merged into ``packings.json``
    (the work folder does not outlive the machine; the packing costs belong to the
    experiment's record)."""
    path = OUT / "packings.json"
    rec = json.loads(path.read_text()) if path.exists() else {}
    for f in sorted(WORK.glob("pack_*/packing.json")):
        d = json.loads(f.read_text())
        rec[f.parent.name] = {k: d.get(k) for k in ("n", "target_pressure", "pressure", "phi", "z", "n_rattlers",
                                                   "force_evaluations", "wall_time_s", "stages", "seed", "loadavg")}
        rec[f.parent.name]["finished"] = time.strftime("%Y-%m-%d %H:%M", time.gmtime(f.stat().st_mtime))
    if rec:
        write_json(path, rec)
    return rec


def _packing_lines() -> list[str]:
    rec = _packings()
    lines = ["## Packings", "", "`screening pack` (FIRE search, defaults) of the runs above, from `packings.json`; "
             "wall time on one core of this machine, at the load average (1 min) noted.", "",
             "| packing | P | phi | Z | evaluations | wall [s] | load |", "|" + "---|" * 7]
    for key, d in sorted(rec.items(), key=lambda kv: (kv[1]["n"] or 0, kv[0])):
        lines.append(f"| {key} | {d['pressure']:.4g} | {d['phi']:.4f} | {d['z']:.3f} | {d['force_evaluations']} | "
                     f"{d['wall_time_s']:.0f} | {_fmt((d.get('loadavg') or [None])[0], '.2g')} |")
    return lines + [""] if rec else []


def _inflight_lines(recs) -> list[str]:
    done = {r["key"] for r in recs}
    runs = {k: v for k, v in _inflight_record().items() if k not in done}
    if not runs:
        return []
    lines = ["## Damped inflations not finished (running, or stopped and resumable)", "",
             "Read from their checkpoints (`protocols.py inflight`, numpy contact balance): the step, "
             "the pressure, max |contact force|, kinetic energy per disk and the rattler fraction. The "
             "run stops at rest (max|F| < 1e-6) or hands over to FIRE once max|F| and sqrt(KE) are "
             "below handover x min(P before, P now) x mean diameter.", "",
             "| run | P before | step | P | max F | KE/disk | rattlers | wall [s] |", "|" + "---|" * 8]
    for key, entries in sorted(runs.items()):
        for e in entries:
            lines.append(f"| {key} | {e['pressure_before']:.3g} | {e['step']} | {e['pressure']:.3g} | "
                         f"{e['fmax']:.2g} | {e['ke']:.2g} | {e['rattlers']:.1%} | {e['wall_time_s']:.0f} |")
    fields = [(key, e, name, e[name]) for key, entries in sorted(runs.items()) for e in entries
              for name in ("snapshot", "rest") if name in e]
    if not fields:
        return lines + [""]
    lines += ["", "### The fields of the unfinished damped runs", "",
              "Each checkpoint above analysed as it is (*snapshot*: not at rest, the field a looser stop of "
              "the dynamics would leave), and the same state relaxed by FIRE to max|F| < 1e-6 (*at rest*, "
              "`protocols.py rest`). Columns as in the run tables; Delta chi2 paper: chi2 of Eq. 2 at the "
              "paper's kappa = 0.023 minus chi2 of Eq. 1, in units of the Eq. 1 chi2/dof (negative: the "
              "paper's kappa fits better).", "",
              "| run | step | field | P | max F | verdict | kappa2 fit | kappa2 dipole | chi2/dof elastic | "
              "r_p (p vs Eq. 1) | Delta chi2 paper | rattlers | FIRE [s] |", "|" + "---|" * 13]
    for key, e, name, f in fields:
        at = f if name == "rest" else e
        lines.append(f"| {key} | {e['step']} | {'at rest' if name == 'rest' else 'snapshot'} | "
                     f"{at['pressure']:.3g} | {at['fmax']:.2g} | {f['row']['model']} | {_pm(f['row'], 'kappa2_fit')} | "
                     f"{_pm(f['row'], 'kappa2_dipole')} | {_fmt(f['row']['chi2_dof_elastic'])} | "
                     f"{_two_zone(f['row'])} | {f['paper_delta_chi2']:.3g} | "
                     f"{at['rattlers']:.1%}{'' if f['rattlers_excluded'] else ' (kept)'} | "
                     f"{_fmt(f.get('wall_time_s') if name == 'rest' else None, '.0f')} |")
    return lines + [""]


def main(argv):
    cmd = argv[1] if len(argv) > 1 else "run"
    if cmd == "report":
        print(report())
        return
    if cmd == "inflight":
        print(inflight())
        print(report())
        return
    if cmd == "rest":
        print(rest(set(argv[2:]) or None))
        print(report())
        return
    if cmd == "figures":
        print("\n".join(map(str, paper_figures())))
        print(report())
        return
    if cmd in ("-h", "--help"):
        print(__doc__.split("Usage::")[1].rstrip())
        return
    if cmd != "run":
        raise SystemExit(f"unknown command {cmd!r}; usage:" + __doc__.split("Usage::")[1].rstrip())
    args = argv[2:]
    only = {}
    for flag in ("--seed", "--protocol"):  # e.g. one process per seed, or the cheap protocols first
        if flag in args:
            i = args.index(flag)
            only[flag] = set(args[i + 1].split(","))
            del args[i:i + 2]
    groups = args or list(GROUPS)
    for g in groups:
        if g not in GROUPS:
            raise SystemExit(f"unknown group {g!r}; groups: {list(GROUPS)}")
    todo = [(n, p, s, spec) for g in groups for n, p, s, spec in GROUPS[g]
            if str(s) in only.get("--seed", {str(s)}) and spec[0] in only.get("--protocol", {spec[0]})]
    if not todo:
        raise SystemExit(f"no run of {groups} matches {only}; see the groups in --help")
    for n, p, s, spec in todo:
        run_one(n, p, s, spec)
        report()


if __name__ == "__main__":
    main(sys.argv)
