"""The groups of runs of the protocol study (:mod:`benchmarks.studies.protocols`) and
the key of each run: data, no code that runs anything.

Each run is ``(n, pressure, seed, (protocol, kn_wall factor, by[, source]))``; ``by``
None is the distributed source (``growth="distributed"``) instead of the central disk.

``ablation-45k-P0.1``
    N = 45 000 (r_out = 129) at P = 0.1, the measured sweep's own packing: the
    step-fire and step-damped inflations that the targets of
    ``benchmarks.perf.bench_particles`` made of it, analysed as they were run (their
    parameters, e.g. the step-damped time step, are in each run file); and step-damped
    again with today's defaults (dt 1e-3, hand-over on the current pressure).
``ablation-5k-P0.4`` / ``ablation-5k-P20``
    N = 5000 (r_out = 43), three seeds at P = 0.4, one at P = 20, every protocol.
``amplitude-5k-P0.4``
    N = 5000, P = 0.4: step-damped at 5 % against 25 % (the latter from the ablation).
``paper-80k-P0.4``
    The paper's scene, N = 80 000 (r_out = 172, r_c = 5) at P = 0.4 (the paper: 0.394),
    seeds 1-3 (seed 1 is the packing of the N = 80 000 target of ``bench_particles``,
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
``trend-45k-P0.4``
    N = 45 000, P = 0.4, seeds 4-6: step-damped, for the size trend (with the seeds 1-3
    of ``ablation-45k-P0.4``).  Like those, stopped in the creep and finished by FIRE
    (``rest``).
``amplitude-20k-P0.4-damped``
    N = 20 000, P = 0.4, seeds 4-6: step-damped at 5 % (the 25 % runs are in
    ``trend-20k-P0.4``).
``distributed-2k-P0.4`` / ``distributed-2k-P29.35`` / ``distributed-20k-P0.4`` / ``distributed-20k-P29.35``
    The research group's distributed source (every radius times g(r),
    :mod:`screening.particles.inflation.distributed`; ``by`` None in the spec) under
    step-damped, beside the central-disk inflation of the same packings (N = 2000) or
    of ``trend-20k-P0.4`` (N = 20 000, seeds 4-6; at P = 29.35 both on fresh packings).
``preparation-2k-P0.4``
    N = 2000, P = 0.4, seeds 1-6: the research group's preparation (only ever compressed,
    each step relaxed by their damped dynamics; ``source`` "group") against the FIRE
    search, each packing inflated by step-damped.
``preparation-fast-2k-P0.4``
    The same seeds by the faster path to the group's preparation (source "group-fast":
    the same damped compression on the native pair, its tight stages handed over to
    FIRE), step-damped: checked against the group's own packings of the same seeds.
``preparation-20k-P0.4``
    N = 20 000, P = 0.4, seeds 4-6 by the faster path, step-damped; their FIRE-search
    counterparts are seeds 4-6 of ``trend-20k-P0.4``.
``preparation-80k-P0.4``
    The paper's scene (N = 80 000, P = 0.4), seed 1 by the faster path, step-damped; its
    FIRE-search counterpart is seed 1 of ``paper-80k-P0.4``.
"""

from __future__ import annotations

__all__ = ["ALL", "DISTRIBUTED", "FIGURES", "GROUPS", "NOTES", "run_key"]

# (protocol, kn_wall factor, by)
ALL = [("staged-fire", 1, 0.25), ("step-fire", 1, 0.25), ("step-damped", 1, 0.25), ("step-damped", 5, 0.25)]
# by None: the distributed source (growth="distributed") instead of the central disk
DISTRIBUTED = ("step-damped", 1, None)
GROUPS = {
    "ablation-45k-P0.1": [(45000, 0.1, 0, (*p, "bench")) for p in [ALL[1], ALL[2]]] + [(45000, 0.1, 0,
                                                                                        ALL[2])],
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
    "trend-45k-P0.4": [(45000, 0.4, seed, ALL[2]) for seed in (4, 5, 6)],
    "amplitude-20k-P0.4-damped": [(20000, 0.4, seed, ("step-damped", 1, 0.05)) for seed in (4, 5, 6)],
    "distributed-2k-P0.4": [(2000, 0.4, seed, p) for seed in (1, 2, 3) for p in (DISTRIBUTED, ALL[2])],
    "distributed-2k-P29.35": [(2000, 29.35, seed, p) for seed in (1, 2, 3) for p in (DISTRIBUTED, ALL[2])],
    "distributed-20k-P0.4": [(20000, 0.4, seed, DISTRIBUTED) for seed in (4, 5, 6)],
    "distributed-20k-P29.35": [(20000, 29.35, seed, p) for seed in (1, 2, 3) for p in (DISTRIBUTED, ALL[2])],
    "preparation-2k-P0.4": [(2000, 0.4, seed, p) for seed in range(1, 7) for p in ((*ALL[2], "group"), ALL[2])],
    "preparation-fast-2k-P0.4": [(2000, 0.4, seed, (*ALL[2], "group-fast")) for seed in range(1, 7)],
    "preparation-20k-P0.4": [(20000, 0.4, seed, (*ALL[2], "group-fast")) for seed in (4, 5, 6)],
    "preparation-80k-P0.4": [(80000, 0.4, 1, (*ALL[2], "group-fast"))],
}


_SMALL = ("At r_out = 43 the paper's kappa = 0.023 is kappa r_out = 1: Eq. 2 lies within 2 % of Eq. 1 "
          "(figure), and the kappa2 errors here (~1e-3) exceed kappa2 = 5.3e-4, so these runs test whether "
          "the protocol changes the profile and the pressure, not whether kappa = 0.023.")
#: groups whose figures are drawn: the profile overlay (report) and Fig. 1/2 (figures)
FIGURES = ("ablation-5k-P0.4", "size-20k-P0.4", "ablation-45k-P0.4", "ablation-45k-P20", "paper-80k-P0.4",
           "paper-80k-P29.35")
NOTES = {
    "preparation-fast-2k-P0.4": "The faster path to the group's preparation (run key `_group-fast`); the "
                                "comparison with the group's own packings is in the preparation section below.",
    "preparation-2k-P0.4": "Two rows per seed: the FIRE search's packing first, then the group's preparation "
                           "(run key `_group`); the comparison is in its own section below.",
    "ablation-5k-P0.4": _SMALL,
    "ablation-5k-P20": _SMALL,
    "amplitude-5k-P0.4": _SMALL,
    "ablation-45k-P0.1": "Analysed as the particle benchmark ran them: the step-damped run used dt = 2e-3 "
                         "and a hand-over threshold on the packing's pressure (before the dt study chose "
                         "1e-3 and the threshold was made to follow the current pressure).",
}


def run_key(n, pressure, seed, protocol, kw, by, source=None):
    growth = "distributed" if by is None else f"by{by:g}"
    return f"n{n}_p{pressure:g}_s{seed}_{protocol}_kw{kw:g}_{growth}" + (f"_{source}" if source else "")
