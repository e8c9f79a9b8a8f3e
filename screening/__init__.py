"""screening — elastic or dipole-screened response of 2D athermal granular solids.

Modules, one per concept of ``physics.md``:

``theory``
    Closed-form radial solutions (Eq. 1 elastic, Eq. 2 Bessel, κ² < 0, κ → 0),
    divergence, dipole line integrals and resonances.
``radial``, ``mesh``, ``fem``, ``scene``
    The 1D radial model, gmsh/structured annulus meshes, the scikit-fem solver for
    classical and dipole-screened elasticity, and the scene dataclass with the
    model-choosing ``solve``.
``contacts``, ``lammps_input``, ``lammps_runtime``, ``packing``, ``inflation``
    Particle runs with LAMMPS: Hertz contact bookkeeping in numpy, pure rendering of
    LAMMPS input, loading the MPI runtime, packings at a target pressure and
    central-disk inflation.
``coarse``, ``kappa``
    Coarse-graining particle displacements (profiles, kernel, projection) and the κ
    estimators (profile fit with model selection, dipole ratio, FE cross-check).
``sweep``, ``transition``, ``figures``, ``demo``
    Resumable pressure sweeps, the transition pressure, the paper's figures and the
    main job.
"""

__version__ = "0.1.0"
