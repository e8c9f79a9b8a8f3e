"""The protocol experiment: do the inflation protocols change the verdict?

The same packings are inflated by each protocol of :mod:`screening.particles.inflation`
(``staged-fire``, ``step-fire``, ``step-damped``, ``step-damped`` in a 5× stiffer wall)
and every inflation is analysed by the same κ estimator (the sweep's
:func:`screening.pipelines.sweep.analyse`: Eq. 1, Eq. 2, κ² < 0, the compliant elastic family,
the graded and two-zone elastic null models).

The groups of runs are listed in :mod:`benchmarks.studies.protocol_groups`.

Each finished run writes a small JSON under ``benchmarks/results/protocols/runs/``
(the run's parameters, cost, pressures, the κ table row, the binned profile); a rerun
skips it, and a killed run resumes from its folder under ``$SCREENING_PROTOCOLS_WORK``
(default ``/tmp/screening-protocols``).  ``report`` rewrites ``report.md`` and the
profile overlay figure from the JSON files alone.

Usage::

    python -m benchmarks.studies.protocols run [GROUP ...] [--seed S,...] [--protocol NAME,...] # default: all
    python -m benchmarks.studies.protocols report
    python -m benchmarks.studies.protocols figures   # Fig. 1 / 2 from the work folders, then report
    python -m benchmarks.studies.protocols inflight  # the unfinished damped runs' checkpoints, then report
    python -m benchmarks.studies.protocols rest [RUN ...]  # FIRE from those checkpoints to rest, analysed
    python -m benchmarks.studies.protocols recompress [RUN ...]  # finished damped runs back to the target P
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks import record
from benchmarks.studies import protocol_inflight
from benchmarks.studies.protocol_distributed import distributed_figure, distributed_lines
from benchmarks.studies.protocol_groups import FIGURES, GROUPS, NOTES, run_key
from benchmarks.studies.protocol_inflight import analyse_inflation
from benchmarks.studies.protocol_inflight import log as _log
from benchmarks.studies.protocol_pooled import pooled_groups, pooled_lines
from benchmarks.studies.protocol_preparation import preparation_lines
from benchmarks.studies.protocol_recompress import recompress as _recompress
from benchmarks.studies.protocol_recompress import recompressed_lines, recompressed_record
from benchmarks.studies.protocol_tables import (HEADER, KAPPA_PAPER, amplitude_lines, damped_lines,
                                                inflight_lines, packing_lines, paper_delta_chi2,
                                                profile_figure, run_table, size_series)
from benchmarks.studies.protocol_trend import bound_lines, trend_lines
from screening.particles.inflation.driver import inflate
from screening.particles.inflation.params import InflateParams
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams
from screening.pipelines.sweep import table_row
from screening.provenance import versions, write_json

__all__ = ["GROUPS", "KAPPA_PAPER", "run_key", "run_one", "report", "paper_delta_chi2", "paper_figures",
           "inflight", "rest", "recompress", "main"]

OUT = record.RESULTS / "protocols"
WORK = Path(os.environ.get("SCREENING_PROTOCOLS_WORK", "/tmp/screening-protocols"))
KN = 2e5
# the research group's preparation: only ever compressed, each step relaxed by their
# damped dynamics (gran/hertz/history, gamma_n 500, fix viscous 0.4); their dt 1e-5 only
# costs time (the adaptation of their script in the field notes ran at 2e-3)
GROUP_PREPARATION = dict(prepare="compress", method="group", dt=2e-3)
# its faster path (issue 27): the same dynamics on the native pair, the tight stages by FIRE
GROUP_FAST_PREPARATION = dict(prepare="compress", method="group-native", tight_method="fire")
#: run source -> packing parameters of the preparation other than the FIRE search
PREPARATIONS = {"group": GROUP_PREPARATION, "group-fast": GROUP_FAST_PREPARATION}


def _packing(n, pressure, seed, prepare=None) -> Path:
    """The packing folder of (n, pressure, seed): the sweep's own N = 45 000 packing for
    seed 0, else a fresh ``screening pack`` (the FIRE search; ``prepare`` a key of
    :data:`PREPARATIONS`: the research group's preparation or its faster path)."""
    if seed == 0:
        from benchmarks.perf.particles_targets import sweep_packing

        return sweep_packing(n, pressure)[0]
    if prepare in PREPARATIONS:
        folder = WORK / f"pack_n{n}_p{pressure:g}_s{seed}_{prepare}"
        pack(PackParams(n=n, pressure=pressure, seed=seed, **PREPARATIONS[prepare]), folder,
             progress=_log if n >= 20000 else None)
        return folder
    folder = WORK / f"pack_n{n}_p{pressure:g}_s{seed}"
    pack(PackParams(n=n, pressure=pressure, seed=seed), folder, progress=None)
    return folder


def _inflation_folder(src: Path, key: str, protocol: str, by: float, kw: float, source=None) -> Path:
    # the targets of bench_particles ran these two on the sweep's packing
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
    prepare = source[0] if source and source[0] in PREPARATIONS else None
    source = [] if prepare else source
    src = _packing(n, pressure, seed, prepare)
    folder = _inflation_folder(src, key, protocol, by, kw, *source)
    ip = InflateParams(by=by, protocol=protocol, kn_wall=None if kw == 1 else kw * KN,
                       growth="distributed" if by is None else "central").validated()
    if source:  # analysed as the benchmark ran it
        inf = json.loads((folder / "inflation.json").read_text())
        if inf["inflation_parameters"].get("protocol", "step-fire") != protocol:
            raise RuntimeError(f"{folder} holds a {inf['inflation_parameters']} inflation, not {protocol}")
    else:
        inf = inflate(folder, ip, progress=_log if n >= 20000 else None)
    t = time.perf_counter()
    k, excluded = analyse_inflation(folder, folder, seed, key)
    summary = json.loads((src / "packing.json").read_text()) if (src / "packing.json").exists() else \
        {"pressure": inf["pressure_before"], "pressure_wall": None, "phi": None, "z": None}
    row = table_row(n, pressure, 0, seed, summary, k)
    rec = {"key": key, "n": n, "pressure_target": pressure, "seed": seed, "protocol": protocol,
           **({"prepare": PREPARATIONS[prepare]} if prepare else {}),
           "inflation_parameters":
               json.loads((folder / "inflation.json").read_text())["inflation_parameters"],
           "rattlers_after": _rattlers(folder), "rattlers_excluded": excluded,
           "kn_wall_factor": kw, "by": by, "handover": ip.handover if protocol == "step-damped" else None,
           "pressure_before": inf["pressure_before"], "pressure_after": inf["pressure_after"],
           "inflation_wall_s": inf["wall_time_s"], "inflation_evaluations": inf["force_evaluations"],
           "damped_steps": inf.get("damped_steps"), "engine": inf.get("engine"),
           "analysis_s": time.perf_counter() - t, "row": row,
           "profile": {m: k["profile"][m] for m in ("r", "d_r", "d_r_err", "count")},
           "r_in": k["r_in"], "r_out": k["r_out"], "d0": k["d0"], "r_wall": inf["r_out"],
           "machine": record.machine(), "loadavg": record.loadavg(), "versions": versions()}
    write_json(out, rec)
    _log(f"{key}: {row['model']} kappa2 fit {row['kappa2_fit']:.3g} dipole {row['kappa2_dipole']:.3g}, "
         f"P {inf['pressure_before']:.3g} -> {inf['pressure_after']:.3g}, {inf['wall_time_s']:.0f} s")
    return rec


def _rattlers(folder) -> float:
    """Fraction of rattlers (fewer than 3 contacts) after the inflation."""
    from screening.particles import contacts as C
    from screening.particles.container import Container
    from screening.particles.inflation.files import load_inflation

    z = load_inflation(folder)
    c = C.contacts(z["x_after"], z.get("radius_after", z["radius"]), Container(float(z["r_out"]), float(z["r_c_after"]), float(z["kn"]),
                                                       float(z["kn_wall"])))
    return float(np.mean(C.rattlers(len(z["radius"]), c)))


def _records():
    return [json.loads(p.read_text()) for p in sorted((OUT / "runs").glob("*.json"))]


def report():
    recs = _records()
    lines = list(HEADER)
    for group, runs in GROUPS.items():
        keys = {run_key(n, p, s, *spec) for n, p, s, spec in runs}
        rows = [r for r in recs if r["key"] in keys]
        lines += [f"## {group}", "", f"{len(rows)} of {len(keys)} runs finished.", ""]
        if group in NOTES:
            lines += [NOTES[group], ""]
        if not rows:
            continue
        lines += run_table(rows)
        lines.append("")
    flight = _inflight_record()
    # the sections that pool seeds take the FIRE search's packings only: the group's
    # preparation makes another ensemble (its own section compares the two)
    search = [r for r in recs if "prepare" not in r]
    lines += size_series(search)
    lines += amplitude_lines(search + _rested_runs({r["key"] for r in recs}))
    lines += damped_lines(search, lambda n, seed: (flight.get(run_key(n, 0.4, seed, "step-damped", 1, 0.25))
                                                   or [{}])[-1])
    groups = pooled_groups(search, flight)
    lines += pooled_lines(groups)
    lines += bound_lines(groups)
    lines += trend_lines(groups)
    lines += inflight_lines(recs, flight)
    lines += distributed_lines(search)
    if distributed_figure(search, OUT / "profiles_distributed.png"):
        lines += ["![d_r(r) of the distributed source with the fitted eigenstrain answer]"
                  "(profiles_distributed.png)", ""]
    lines += preparation_lines(recs, _packings())
    lines += recompressed_lines(recompressed_record(OUT))
    lines += packing_lines(_packings())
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
    record.write_markdown(OUT / "report.md", "\n".join(lines))
    return OUT / "report.md"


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
            out.append({"n": n, "pressure_target": p, "seed": seed, "protocol": spec[0],
                        "kn_wall_factor": spec[1],
                        "by": spec[2], "key": key, "row": r["row"], "pressure_after": r["pressure"],
                        "mark": "*"})
    return out


def _inflight_record() -> dict:
    return protocol_inflight.inflight_record(OUT)


def _figure(recs, group="ablation-5k-P0.4"):
    """:func:`protocol_tables.profile_figure` of ``group``'s finished runs and its
    unfinished damped runs' last fields, into ``profiles_<group>.png``."""
    keys = {run_key(n, p, s, *spec) for n, p, s, spec in GROUPS[group]}
    rows = [r for r in recs if r["key"] in keys]
    rows += _inflight_fields(keys - {r["key"] for r in rows})
    if not rows:
        return None
    return profile_figure(rows, group, OUT / f"profiles_{group}.png")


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


def inflight() -> Path:
    """:func:`protocol_inflight.inflight` of this study's folders."""
    return protocol_inflight.inflight(OUT, WORK)


def rest(keys=None) -> Path:
    """:func:`protocol_inflight.rest` of this study's folders."""
    return protocol_inflight.rest(OUT, WORK, keys)


def recompress(keys=None) -> Path:
    """:func:`protocol_recompress.recompress` of this study's folders."""
    return _recompress(OUT, WORK, keys)


def _packings() -> dict:
    """The packings of the work folder with their cost, merged into ``packings.json``
    (the work folder does not outlive the machine; the packing costs belong to the
    experiment's record)."""
    path = OUT / "packings.json"
    rec = json.loads(path.read_text()) if path.exists() else {}
    for f in sorted(WORK.glob("pack_*/packing.json")):
        d = json.loads(f.read_text())
        rec[f.parent.name] = {k: d.get(k) for k in ("n", "target_pressure", "pressure", "phi", "z",
                                                    "n_rattlers",
                                                   "force_evaluations", "wall_time_s", "stages", "seed",
                                                   "loadavg")}
        rec[f.parent.name]["finished"] = time.strftime("%Y-%m-%d %H:%M", time.gmtime(f.stat().st_mtime))
    if rec:
        write_json(path, rec)
    return rec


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
    if cmd == "recompress":
        print(recompress(set(argv[2:]) or None))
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
