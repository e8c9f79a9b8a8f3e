"""KappaOptions (screening.analysis.kappa.options): bad settings name the parameter."""

import pytest

from screening.analysis import kappa as K
from screening.errors import ParameterError


@pytest.mark.parametrize("kwargs,name", [
    (dict(method="spline"), "method"), (dict(d0_mode="half"), "d0"), (dict(bins=2), "bins"),
    (dict(alpha=0.0), "alpha"), (dict(sectors=2), "sectors"), (dict(bootstrap=150), "bootstrap"),
    (dict(dipole_bin_layers=0.0), "dipole_bin_layers"), (dict(inner_layers=-1), "inner_layers"),
    (dict(exclude_layers=(-1.0,)), "exclude_layers"),
])
def test_bad_options(kwargs, name):
    with pytest.raises(ParameterError) as info:
        K.KappaOptions(**kwargs)
    assert info.value.name == name
