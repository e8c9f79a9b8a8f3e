"""Fresh-process ``screening solve --model fem2d`` on the paper scene at 1e-6
(issue 15 target: <= 1.5 s wall, imports included).

Runs the console script ``REPEAT`` times in new processes, recording the wall time,
the CPU time of the child (user + sys: what the process itself costs, less
sensitive to the other jobs on the machine than the wall time) and the load average,
plus the solver's own ``time_s``.  Writes ``results/fem_cli.json`` and ``.md``.
Run: ``python -m benchmarks.perf.bench_cli_cold``.
"""

import json
import os
import resource
import shutil
import statistics
import subprocess
import time

from benchmarks import record

__all__ = ["main"]

REPEAT = 5
ARGS = ["solve", "--r-in", "5", "--r-out", "172", "--d0", "1.25", "--kappa", "0.023",
        "--model", "fem2d", "--tol", "1e-6", "--json"]


def main():
    exe = shutil.which("screening")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    rows = []
    for _ in range(REPEAT):
        load = record.loadavg()[0]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        out = subprocess.run([exe, *ARGS], capture_output=True, text=True, env=env,
                             check=True).stdout
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        res = json.loads(out)
        rows.append({"wall_s": wall, "cpu_s": cpu, "load1": load,
                     "time_s": res["time_s"], "dofs": res["dofs"],
                     "error_estimate": res["error_estimate"]})
        print(f"wall {wall:.2f} s, cpu {cpu:.2f} s, load {load:.1f}, "
              f"solve total {res['time_s']['total']:.3f} s", flush=True)
    best = min(rows, key=lambda r: r["wall_s"])
    data = {**record.header(), "command": ["screening", *ARGS],
            "rows": rows, "best_wall_s": best["wall_s"],
            "best_cpu_s": min(r["cpu_s"] for r in rows),
            "median_wall_s": statistics.median(r["wall_s"] for r in rows),
            "median_cpu_s": statistics.median(r["cpu_s"] for r in rows)}
    lines = ["# Fresh-process `screening solve --model fem2d`, paper scene, tol 1e-6", "",
             f"Machine: {record.machine_line(data['machine'])}. Command: `{' '.join(data['command'])}`. "
             "CPU = user + sys of the child process (imports included); the wall time "
             "also holds the waits for the two cores, which other developers' jobs "
             "shared (load average per run below).", ""]
    lines += record.table(
        ["run", "wall [s]", "CPU [s]", "load avg (1 min)", "solve total [s]", "dofs", "estimate"],
        [(i, f"{r['wall_s']:.2f}", f"{r['cpu_s']:.2f}", f"{r['load1']:.1f}", f"{r['time_s']['total']:.3f}",
          r["dofs"], f"{r['error_estimate']:.2e}") for i, r in enumerate(rows)])
    lines += ["", f"Best wall {data['best_wall_s']:.2f} s, median wall "
              f"{data['median_wall_s']:.2f} s; best CPU {data['best_cpu_s']:.2f} s, median "
              f"CPU {data['median_cpu_s']:.2f} s (target: 1.5 s wall)."]
    record.write_result("fem_cli", data, lines)


if __name__ == "__main__":
    main()
