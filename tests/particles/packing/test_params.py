"""Packing parameters: everything checked before any file is written."""

import pytest

from screening.errors import ParameterError
from screening.particles.container import Container
from screening.particles.packing.driver import pack
from screening.particles.packing.params import PackParams, default_r_c, default_r_out


# ----------------------------------------------------------------- bad inputs

@pytest.mark.parametrize("kw, name", [
    (dict(n=9, pressure=1.0), "n"),
    (dict(n=100, pressure=0.0), "pressure"),
    (dict(n=100, pressure=-1.0), "pressure"),
    (dict(n=100, pressure=1e4), "pressure"),        # beyond 0.01 kn: Hertz meaningless
    (dict(n=100, pressure=1e-5), "pressure"),       # not resolvable at force_tol 1e-6
    (dict(n=100, pressure=1.0, method="nope"), "method"),
    (dict(n=100, pressure=1.0, r_c=50.0), "r_c"),
    (dict(n=100, pressure=1.0, force_tol=0.0), "force_tol"),
])
def test_bad_inputs_raise_before_any_file(tmp_path, kw, name):
    out = tmp_path / "run"
    with pytest.raises(ParameterError) as e:
        pack(PackParams(**kw), out, progress=None)
    assert e.value.name == name
    assert not out.exists()


def test_resolved_fills_the_container_defaults():
    p = PackParams(n=80000, pressure=1.0).resolved()
    assert (p.r_out, p.r_c, p.kn_wall) == (default_r_out(80000), 5.0, p.kn)
    assert p.r_out == pytest.approx(172.0)
    assert p.container == Container(p.r_out, 5.0, 2e5, 2e5)
    assert PackParams(n=100, pressure=1.0, kn_wall=3e5).resolved().container.kn_wall == 3e5
    assert default_r_c(12.0) == 3.0


def test_tight_method_must_be_a_fire_method_of_a_staged_preparation():
    with pytest.raises(ParameterError, match="tight_method.*fire"):
        PackParams(n=200, pressure=1.0, method="group-native", tight_method="md").resolved()
    with pytest.raises(ParameterError, match="tight_method.*pressure"):
        PackParams(n=200, pressure=1.0, prepare="pressure", tight_method="fire").resolved()
    p = PackParams(n=200, pressure=1.0, prepare="compress", method="group-native", tight_method="fire")
    assert p.resolved().identity()["tight_method"] == "fire"
