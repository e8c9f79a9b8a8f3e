"""The public API of `screening`: ``__all__`` is the documented list, every name is the
object of its documented home module, ``import screening`` stays light, and a user's own
arrays go through it in a few lines to the verdict their known κ calls for."""

import subprocess
import sys
from importlib import import_module

import numpy as np
import pytest

import screening

# the public names, in __all__'s order, under the module the package docstring names
# as their home
BY_HOME = [
    ("scene.scene", ["Scene", "Result"]),
    ("scene.solve", ["solve"]),
    ("continuum.material", ["Material", "tabulated"]),
    ("continuum.radial", ["solve_radial"]),
    ("continuum.theory", ["RadialSolution", "radial_displacement"]),
    ("continuum.resonances", ["resonances", "resonance_determinant"]),
    ("analysis.kappa", ["estimate_kappa", "KappaOptions", "KappaResult", "inject_screened"]),
    ("analysis.kappa.readers", ["read", "read_lammps_dump", "read_dump_pair", "read_inflation",
                                "ParticleData"]),
    ("particles.packing.driver", ["pack"]),
    ("particles.packing.params", ["PackParams"]),
    ("particles.inflation.driver", ["inflate"]),
    ("particles.inflation.params", ["InflateParams"]),
    ("errors", ["ParameterError", "ResonanceError"]),
]
HOMES = {name: home for home, names in BY_HOME for name in names}


def test_all_is_the_documented_list():
    assert screening.__all__ == ["__version__", *HOMES]
    assert screening.__version__ == "0.1.0"
    assert set(screening.__all__) <= set(dir(screening))
    for name in HOMES:  # each is named in the package docstring
        assert f"`{name}`" in screening.__doc__, name


@pytest.mark.parametrize("name", sorted(HOMES))
def test_name_is_the_object_of_its_home_module(name):
    assert getattr(screening, name) is getattr(import_module(f"screening.{HOMES[name]}"), name)


def test_unknown_name_raises():
    with pytest.raises(AttributeError, match="no_such_name"):
        screening.no_such_name  # noqa: B018


def test_import_is_light():
    code = ("import sys, screening; print(sorted(m for m in ('numpy', 'scipy', 'skfem', 'lammps') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def _own_arrays(kappa2, seed=0, centre=(200.0, 200.0)):
    """A user's own arrays: disks uniform in the annulus 5 < r < 172 about ``centre``, the
    radial displacement of a known κ² (0: Eq. 1 elastic) plus noise of 0.1."""
    from screening import RadialSolution

    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(5.0**2, 172.0**2, 40000))
    t = rng.uniform(-np.pi, np.pi, r.size)
    x = np.column_stack([r * np.cos(t), r * np.sin(t)]) + np.asarray(centre)
    d_r = RadialSolution(5.0, 172.0, 1.25, kappa2).displacement(r) + 0.1 * rng.normal(size=r.size)
    return x, d_r[:, None] * np.column_stack([np.cos(t), np.sin(t)])


def test_ten_lines_on_your_own_arrays():
    from screening import KappaOptions, KappaResult, estimate_kappa

    x, d = _own_arrays(0.02**2)
    res = estimate_kappa(x, d, r_in=5.0, r_out=172.0, options=KappaOptions(fe_check=False))
    assert isinstance(res, KappaResult)
    assert res.model == "screened" and res.kappa == pytest.approx(0.02, rel=0.01)
    assert abs(res.kappa2 - 0.02**2) < 3 * res.kappa2_err


def test_elastic_arrays_give_the_elastic_verdict():
    from screening import KappaOptions, estimate_kappa

    x, d = _own_arrays(0.0, seed=1, centre=(-50.0, -50.0))
    res = estimate_kappa(x, d, r_in=5.0, r_out=172.0, options=KappaOptions(fe_check=False))
    assert res.model == "elastic" and res.kappa == 0.0
    assert abs(res.fit.kappa2) < 3 * res.fit.kappa2_err


def test_bad_annulus_names_the_parameter():
    from screening import ParameterError, estimate_kappa

    x, d = _own_arrays(0.0)
    with pytest.raises(ParameterError) as exc:
        estimate_kappa(x, d, r_in=200.0, r_out=172.0)
    assert exc.value.name == "r_in"
