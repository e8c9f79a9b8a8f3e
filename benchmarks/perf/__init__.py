"""Speed and accuracy benchmarks (``python -m benchmarks.perf.<name>``).

Modules
-------
bench_fem
    2D FEM and the radial model: speed against error, solvers, gmsh meshes, hard cases.
fem_report
    ``fem.md`` from ``bench_fem``'s record.
bench_fem_family
    fem2d against NGSolve on a family of random annulus scenes.
ngsolve_worker
    NGSolve's side of ``bench_fem_family``, run in a separate Python that has NGSolve.
bench_cli_cold
    Fresh-process ``screening solve --model fem2d`` on the paper scene.
bench_theory
    The closed-form theory: speed and accuracy against mpmath.
bench_kappa
    The κ estimators on synthetic data.
bench_particles
    LAMMPS packings: relaxation methods, cost against N and 1/P, threads, ranks.
particles_targets
    Issue 12's wall-time targets (the ``targets`` section), and the measured sweep's packing.
particles_report
    ``particles.md`` and ``particles.png`` from the records.
particles_work
    The particle benchmarks' work folder and progress log.
bench_warm
    Warm-started packings (a pack reused at a lower pressure).
"""

__all__: list[str] = []
