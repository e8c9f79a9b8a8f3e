"""screening — elastic or dipole-screened response of 2D athermal granular solids.

The public API (``from screening import …``; names resolve on first use, so
``import screening`` stays light):

Scene and solve
    :class:`Scene`, :func:`solve`, :class:`Result` (:mod:`screening.scene.solve`);
    :class:`Material` (constant or graded in r), :func:`tabulated`
    (:mod:`screening.continuum.material`); :func:`solve_radial` (:mod:`screening.continuum.radial`).
Closed forms
    :class:`RadialSolution`, :func:`radial_displacement` (:mod:`screening.continuum.theory`);
    :func:`resonances`, :func:`resonance_determinant` (:mod:`screening.continuum.resonances`).
κ from a displacement field
    :func:`estimate_kappa`, :class:`KappaOptions`, :class:`KappaResult`,
    :func:`inject_screened` (:mod:`screening.analysis.kappa`).
Readers
    :func:`read`, :func:`read_lammps_dump`, :func:`read_dump_pair`,
    :func:`read_inflation`, :class:`ParticleData` (:mod:`screening.analysis.kappa.readers`).
Particle runs
    :func:`pack`, :class:`PackParams`, :func:`inflate`, :class:`InflateParams`
    (:mod:`screening.particles.packing`, :mod:`screening.particles.inflation`).
Errors
    :class:`ParameterError` (names the parameter and what is allowed),
    :class:`ResonanceError` (:mod:`screening.errors`).

Subpackages, one per part of ``docs/physics.md``:

``continuum``
    Closed-form radial solutions (Eq. 1 elastic, Eq. 2 Bessel, κ² < 0, κ → 0),
    resonances, materials and the 1D radial model.
``fem``, ``scene``
    gmsh/structured annulus meshes and the scikit-fem solver for classical and
    dipole-screened elasticity; the scene dataclass with the model-choosing ``solve``.
``particles``
    Particle runs with LAMMPS (``lammps``: input rendering, MPI runtime, plugin):
    Hertz contact bookkeeping, packings at a target pressure, central-disk inflation.
``analysis``
    Coarse-graining particle displacements (profiles, kernel, projection) and the κ
    estimators (``kappa``: models, dipole, selection rule, bootstrap, readers).
``pipelines``
    Resumable pressure sweeps (``sweep``), the transition pressure, the paper's
    figures and the main job (``demo``).
``cli``
    The ``screening`` console script (parsing and formatting; ``commands``).
"""

from importlib import import_module

__version__ = "0.1.0"

_EXPORTS = {
    "Scene": "scene.scene", "Result": "scene.scene", "solve": "scene.solve",
    "Material": "continuum.material", "tabulated": "continuum.material",
    "solve_radial": "continuum.radial",
    "RadialSolution": "continuum.theory", "radial_displacement": "continuum.theory",
    "resonances": "continuum.resonances", "resonance_determinant": "continuum.resonances",
    "estimate_kappa": "analysis.kappa", "KappaOptions": "analysis.kappa",
    "KappaResult": "analysis.kappa", "inject_screened": "analysis.kappa",
    "read": "analysis.kappa", "read_lammps_dump": "analysis.kappa",
    "read_dump_pair": "analysis.kappa", "read_inflation": "analysis.kappa",
    "ParticleData": "analysis.kappa",
    "pack": "particles.packing.driver", "PackParams": "particles.packing.params",
    "inflate": "particles.inflation.driver", "InflateParams": "particles.inflation.params",
    "ParameterError": "errors", "ResonanceError": "errors",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'screening' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
