"""Run under ``mpiexec -n 3 python -m mpi4py.futures``: prints the worker pid and the
(start, end) wall-clock times of four jobs run with ``workers`` = argv[1] (``all``: the
pool's default)."""

import json
import os
import sys
import time

from screening.pipelines.sweep.executor import Executor


def pid_after_a_while(_):
    t0 = time.time()
    time.sleep(0.5)  # long enough that a free worker would be given the next job
    return os.getpid(), t0, time.time()


if __name__ == "__main__":
    workers = None if sys.argv[1] == "all" else int(sys.argv[1])
    with Executor("mpi", workers) as ex:
        runs = [r for _, r in ex.results(pid_after_a_while, [(k, (k,)) for k in range(4)])]
    print(json.dumps({"client": os.getpid(), "runs": runs}))
