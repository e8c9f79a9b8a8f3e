"""The public API of `screening`: every name in __all__ resolves, and a user's own arrays
go through it in a few lines."""

import numpy as np
import pytest

import screening


def test_every_public_name_resolves():
    for name in screening.__all__:
        assert getattr(screening, name) is not None, name
    assert {"Scene", "solve", "RadialSolution", "estimate_kappa", "KappaResult",
            "read_lammps_dump", "read_dump_pair", "read_inflation", "pack",
            "inflate"} <= set(screening.__all__)
    with pytest.raises(AttributeError):
        screening.no_such_name  # noqa: B018


def test_ten_lines_on_your_own_arrays():
    from screening import KappaOptions, RadialSolution, estimate_kappa

    rng = np.random.default_rng(0)
    r = np.sqrt(rng.uniform(5.0**2, 172.0**2, 40000))
    t = rng.uniform(-np.pi, np.pi, r.size)
    x = np.column_stack([r * np.cos(t), r * np.sin(t)]) + 200.0  # centre at (200, 200)
    d_r = RadialSolution(5.0, 172.0, 1.25, 0.02**2).displacement(r) + 0.1 * rng.normal(size=r.size)
    d = d_r[:, None] * np.column_stack([np.cos(t), np.sin(t)])
    res = estimate_kappa(x, d, r_in=5.0, r_out=172.0, options=KappaOptions(fe_check=False))
    assert res.model == "screened" and res.kappa == pytest.approx(0.02, rel=0.01)
