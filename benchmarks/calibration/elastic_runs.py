r"""Measured elastic runs whose non-affine noise the end-to-end calibration draws from
(:mod:`benchmarks.calibration.bench_kappa_e2e`, the ``pool`` worlds).

One file per run in ``benchmarks/data/elastic_runs/KEY.npz``, in the format of the
shipped N = 45 000 runs (``screening/data/large_N45000_*.npz``): ``x_before`` [length]
and ``d`` [length] of the load-bearing disks (the rattlers the study leaves out are left
out here too), float32; ``r_in``, ``r_out``, ``d0`` [length] of the analysis; the run
record's pressures, its κ² by the fit and the dipole, and the versions it ran with, as
JSON in ``provenance``.

``python -m benchmarks.calibration.elastic_runs export WORK_FOLDER ...`` writes the file
of each protocol-study inflation folder named (``WORK/KEY`` with ``inflation.npz`` and
``kappa.json``), after checking that the folder's κ analysis is the committed run
record's (``benchmarks/results/protocols/runs/KEY.json``): a regenerated run must be the
run of the study, bit for bit.

The independent-runs ensembles (the ``runs`` worlds): ``python -m
benchmarks.calibration.elastic_runs ensemble KEY FIRST STOP`` packs and inflates seeds
FIRST … STOP − 1 of the scene ``ENSEMBLES[KEY]`` into ``_work/ensemble`` (or
``$SCREENING_ENSEMBLE_WORK``), resumably; they are not in git, since a run is remade from
its seed.  :func:`ensemble_noise` gives each run's noise with its own ring-mean
deviation kept.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from screening.analysis.kappa import read_inflation
from screening.particles.packing.params import PackParams
from screening.provenance import versions, write_npz

__all__ = ["DATA", "POOLS", "ENSEMBLES", "pool_files", "export", "ensemble_folder", "make_ensemble",
           "ensemble_noise"]

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "benchmarks" / "data" / "elastic_runs"
RUNS = ROOT / "benchmarks" / "results" / "protocols" / "runs"

_KEYS = {f"s{s}": f"n20000_p0.4_s{s}_step-damped_kw1_by0.25" for s in (4, 5, 6)} | \
    {f"s{s}g": f"n20000_p0.4_s{s}_step-damped_kw1_by0.25_group-fast" for s in (5, 6)}
#: pools of runs of one scene and protocol (key → run keys): N = 20 000, P = 0.4,
#: 25 % step-damped inflation, elastic by the study's rule; the FIRE search's packings
#: (seeds 4-6) and the group's compression (seeds 5, 6, ``_group-fast``): all five
#: (``pool20k``) and each alone (``20k_s4`` ... ``20k_s6g``)
POOLS = {"pool20k": tuple(_KEYS.values())} | {f"20k_{k}": (v,) for k, v in _KEYS.items()}


#: the independent-runs ensembles (key → scene): one packing and one inflation per seed
#: (N = 2000 at P = 0.4: 3.5 s to pack and 2.6 s to inflate on one core)
ENSEMBLES = {"p0.4": PackParams(n=2000, pressure=0.4), "p29.35": PackParams(n=2000, pressure=29.35)}
#: where its runs are made (not in git: they are remade from their seeds)
ENSEMBLE_WORK = Path(os.environ.get("SCREENING_ENSEMBLE_WORK", ROOT / "_work" / "ensemble"))


def pool_files(pool: str) -> tuple[Path, ...]:
    """The files of ``pool`` (a key of :data:`POOLS`); a missing one is an error that
    says how to make it."""
    files = tuple(DATA / f"{key}.npz" for key in POOLS[pool])
    missing = [f.name for f in files if not f.exists()]
    if missing:
        raise FileNotFoundError(f"pool {pool!r}: {missing} not in {DATA}; make them with "
                                "`python -m benchmarks.calibration.elastic_runs export WORK/KEY`")
    return files


def export(folder: Path) -> Path:
    """Write the noise file of the inflation ``folder`` (its name is the run key) and
    return its path; refuse a folder whose κ analysis is not the committed record's."""
    folder = Path(folder)
    key = folder.name
    rec = json.loads((RUNS / f"{key}.json").read_text())
    k = json.loads((folder / "kappa.json").read_text())
    row = rec["row"]
    for name, got in (("kappa2_fit", k["fit"]["kappa2"]), ("kappa2_dipole", k["dipole"]["kappa2"])):
        if got != row[name]:
            raise ValueError(f"{folder}: {name} {got!r} is not the committed record's {row[name]!r}")
    data = read_inflation(folder / "inflation.npz", exclude_rattlers=rec.get("rattlers_excluded", True))
    keep = slice(None) if data.mask is None else data.mask
    x, d = data.positions[keep], data.displacements[keep]
    prov = {"key": key, "row": {m: row[m] for m in ("model", "kappa2_fit", "kappa2_fit_err",
                                                   "kappa2_dipole", "kappa2_dipole_err")},
            "pressure_before": rec["pressure_before"], "pressure_after": rec["pressure_after"],
            "rattlers_excluded": rec.get("rattlers_excluded", True), "n_analysed": int(len(x)),
            "versions_run": rec["versions"], "versions_export": versions()}
    DATA.mkdir(parents=True, exist_ok=True)
    return write_npz(DATA / f"{key}.npz", x_before=x.astype(np.float32), d=d.astype(np.float32),
                     r_in=data.r_in, r_out=data.r_out, d0=data.d0, provenance=json.dumps(prov))


def ensemble_folder(seed: int, ensemble: str = "p0.4") -> Path:
    """The work folder of seed ``seed`` of the independent-runs ensemble ``ensemble``."""
    p = ENSEMBLES[ensemble]
    return ENSEMBLE_WORK / f"n{p.n}_p{p.pressure:g}_s{seed}"


def _say(message: str) -> None:
    print(message, flush=True)


def make_ensemble(seeds: range, ensemble: str = "p0.4", progress=_say) -> None:
    """Pack and inflate (step-damped, 25 %) every seed of ``seeds`` not yet done, in
    :data:`ENSEMBLE_WORK` (resumable: a finished run is reused, an unfinished one
    resumed); one line per run."""
    from screening.particles.inflation.driver import inflate
    from screening.particles.inflation.params import InflateParams
    from screening.particles.packing.driver import pack

    for seed in seeds:
        folder = ensemble_folder(seed, ensemble)
        if (folder / "inflation.json").exists():
            continue
        t = time.perf_counter()
        pk = pack(dataclasses.replace(ENSEMBLES[ensemble], seed=seed), folder, progress=None)
        inf = inflate(folder, InflateParams(protocol="step-damped"), progress=None)
        progress(f"[ensemble {ensemble}] seed {seed}: P {pk['pressure']:.4g} -> {inf['pressure_after']:.4g}, "
                 f"{time.perf_counter() - t:.1f} s, load {os.getloadavg()[0]:.2f}")


def _run_profile(folder: Path, edges: np.ndarray):
    """(x, d, r, e_r, r_in, r_out, radial and azimuthal bin sums, counts) of one ensemble
    run's load-bearing disks on the radial bins ``edges`` (r, e_r per disk)."""
    data = read_inflation(folder / "inflation.npz")
    keep = slice(None) if data.mask is None else data.mask
    x, d = data.positions[keep], data.displacements[keep]
    r = np.hypot(*x.T)
    er = x / r[:, None]
    dr, dt = np.sum(d * er, 1), er[:, 0] * d[:, 1] - er[:, 1] * d[:, 0]
    idx = np.clip(np.digitize(r, edges) - 1, 0, len(edges) - 2)
    m = len(edges) - 1
    return (x, d, r, er, data.r_in, data.r_out, np.bincount(idx, dr, m), np.bincount(idx, dt, m),
            np.bincount(idx, None, m))


@functools.cache
def ensemble_noise(stop: int, ensemble: str = "p0.4", bins: int = 120) -> tuple:
    """The noise of each run of seeds 1 … ``stop`` − 1 of the ensemble ``ensemble``: its displacement
    less the ensemble's mean profile without it (radial and azimuthal, ``bins`` radial
    bins, linearly interpolated), so that each run keeps its own deviation of the
    angular mean (the part a sector resample cannot reproduce).  A tuple of
    (x, noise, r_in, r_out) per run, in seed order."""
    folders = [ensemble_folder(s, ensemble) for s in range(1, stop)]
    missing = [f.name for f in folders if not (f / "inflation.npz").exists()]
    if missing:
        raise FileNotFoundError(f"ensemble runs {missing[:3]}... not in {ENSEMBLE_WORK}; make them with "
                                f"`python -m benchmarks.calibration.elastic_runs ensemble {ensemble} 1 {stop}`")
    r_c, r_out = ENSEMBLES[ensemble].resolved().r_c, ENSEMBLES[ensemble].resolved().r_out
    edges = np.linspace(r_c, r_out, bins + 1)
    runs = [_run_profile(f, edges) for f in folders]
    tot = [sum(run[k] for run in runs) for k in (6, 7, 8)]
    mid = 0.5 * (edges[1:] + edges[:-1])
    out = []
    for x, d, r, er, r_in, r_out_, sr, st, n in runs:
        # leave-one-out: the run's own mean would take its own deviation out
        c = np.maximum(tot[2] - n, 1)
        mr, mt = (tot[0] - sr) / c, (tot[1] - st) / c
        et = np.c_[-er[:, 1], er[:, 0]]
        noise = d - np.interp(r, mid, mr)[:, None] * er - np.interp(r, mid, mt)[:, None] * et
        out.append((x, noise, r_in, r_out_))
    return tuple(out)


def main(argv):
    if len(argv) >= 2 and argv[0] == "export":
        for folder in argv[1:]:
            print(export(Path(folder)))
    elif len(argv) == 4 and argv[0] == "ensemble":
        make_ensemble(range(int(argv[2]), int(argv[3])), argv[1])
    else:
        raise SystemExit("usage: python -m benchmarks.calibration.elastic_runs export WORK/KEY ... | "
                         f"ensemble {{{','.join(ENSEMBLES)}}} FIRST_SEED STOP_SEED")


if __name__ == "__main__":
    main(sys.argv[1:])
