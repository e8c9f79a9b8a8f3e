"""A sweep on a Dask cluster: the same rows as on one machine, whatever the workers see.

Starts a local Dask cluster (two worker processes on 127.0.0.1, each in a scratch folder
of its own, as workers on other nodes would be), points the sweep at its scheduler and
runs it.  The workers compute in their own folders (``worker_dir``) and send every
task's row and small files back; the client writes them into ``out``.  On a real
cluster, start ``dask scheduler`` and ``dask worker`` on the nodes (``docs/sweep.md``,
"On a cluster") and pass the scheduler's address instead.  Needs
``pip install 'screening[dask]'``.
"""

import sys
import tempfile

from screening.pipelines.sweep import SweepSpec, run_sweep


def main(out="sweep-dask-example", n=300, pressures=(20.0, 2.0), bootstrap=200):
    from dask.distributed import LocalCluster

    spec = SweepSpec(n=n, pressures=pressures, samples=1, bootstrap=bootstrap, fe_check=False)
    with tempfile.TemporaryDirectory() as scratch, \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                         dashboard_address="127.0.0.1:0") as cluster:
        table = run_sweep(spec, out, executor="dask", scheduler=cluster.scheduler_address,
                          worker_dir=scratch, progress=lambda m: print(m, file=sys.stderr))
    for r in table["rows"]:
        print(f"P = {r['pressure_target']:g}: phi = {r['phi']:.4f}, {r['model']}, "
              f"kappa^2 fit {r['kappa2_fit']:.3g} +- {r['kappa2_fit_err']:.2g}")
    return table["rows"]


if __name__ == "__main__":
    main()
