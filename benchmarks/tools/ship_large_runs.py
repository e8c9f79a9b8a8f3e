"""Copy the highest- and lowest-pressure finished tasks of a sweep into the package
(``screening/data/large_N<N>_P<P>.npz``: positions before inflation and displacements
as float32, ~0.7 MB per 45 000 disks compressed) and the sweep's results table
(``screening/data/sweep_N<N>.json``), for ``screening demo``.  Sample 0 of each end is
shipped.

Run: ``python -m benchmarks.tools.ship_large_runs benchmarks/results/sweep_N45000``.
"""

import json
import sys
from pathlib import Path

import numpy as np

from benchmarks.record import ROOT
from screening.analysis.kappa import read_inflation
from screening.provenance import to_json, versions, write_json, write_npz
from screening.pipelines.sweep import collect, task_dir

__all__ = ["main"]

DATA = ROOT / "screening" / "data"


def main(sweep_dir):
    root = Path(sweep_dir)
    rows = [r for r in collect(root)["rows"] if r["sample"] == 0]
    if not rows:
        raise SystemExit(f"{root}: no finished task")
    picks = {id(r): r for r in (max(rows, key=lambda r: r["pressure_target"]),
                                min(rows, key=lambda r: r["pressure_target"]))}.values()
    # Raw inflation.npz files are not kept in git, so a fresh checkout can rebuild only
    # the tasks it ran itself; an end whose shipped file already exists keeps that file.
    plan = []
    for r in picks:
        folder = task_dir(root, r["pressure_target"], r["sample"])
        name = DATA / f"large_N{r['n']}_P{r['pressure_target']:g}.npz"
        raw = (folder / "inflation.npz").exists()
        if not raw and not name.exists():
            raise SystemExit(f"{folder}/inflation.npz is missing and {name.name} was never "
                             "shipped: rerun that task here first (nothing was changed)")
        plan.append((r, folder, name, raw))
    keep = set()
    for r, folder, name, raw in plan:
        keep.add(name)
        if not raw:
            print(f"kept {name} (no raw inflation.npz here to rebuild it from)")
            continue
        d = read_inflation(folder)
        write_npz(name, x_before=d.positions.astype(np.float32),
                  d=d.displacements.astype(np.float32),
                  r_in=d.r_in, r_out=d.r_out, d0=d.d0,
                  pressure_target=r["pressure_target"], pressure=r["pressure"],
                  pressure_wall=r["pressure_wall"], phi=r["phi"], z=r["z"],
                  n_rattlers=r["n_rattlers"], n=r["n"], seed=r["seed"],
                  provenance=np.array(to_json({"source": str(folder), "row": r,
                                               "versions": versions()})))
        print(f"wrote {name} ({name.stat().st_size / 1e6:.2f} MB)")
    # the demo analyses every shipped run: drop those no longer at either end
    for old in DATA.glob(f"large_N{rows[0]['n']}_P*.npz"):
        if old not in keep:
            old.unlink()
            print(f"removed {old}")
    table = json.loads((root / "results.json").read_text())
    target = DATA / f"sweep_N{rows[0]['n']}.json"
    write_json(target, table)
    print(f"wrote {target} ({len(table['rows'])} rows)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results/sweep_N45000")
