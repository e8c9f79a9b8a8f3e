"""The particle benchmarks' work folder and progress log (shared by
:mod:`benchmarks.perf.bench_particles` and :mod:`benchmarks.perf.particles_targets`)."""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["WORK", "log"]

#: packings and inflations of the benchmarks (resumable), outside the checkout
WORK = Path(os.environ.get("SCREENING_BENCH_WORK", tempfile.gettempdir())) / "screening-bench-particles"


def log(msg):
    """One progress line on stderr, stamped with the time."""
    sys.stderr.write(f"[bench {time.strftime('%H:%M:%S')}] {msg}\n")
    sys.stderr.flush()
