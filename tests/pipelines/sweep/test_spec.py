"""The sweep's spec and the spec of one task; errors name the parameter."""

import dataclasses

import pytest

from screening.errors import ParameterError
from screening.particles.inflation.protocols import PROTOCOLS
from screening.pipelines.sweep.spec import SYSTEM_DEFAULTS, SweepSpec, TaskSpec, pressure_range


def test_task_spec_carries_the_sweep_settings_and_the_sample_seed():
    spec = SweepSpec(n=300, pressures=(2, 20.0), samples=3, seed=7, method="fire", force_tol=1e-7,
                     by=0.5, bootstrap=300, fe_check=False, protocol="step-damped", kn_wall=2.0)
    t = spec.task(2.0, 2)
    assert t == TaskSpec(n=300, pressure=2.0, sample=2, seed=9, method="fire", force_tol=1e-7, by=0.5,
                         protocol="step-damped", kn_wall=2.0, bootstrap=300, fe_check=False)
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.seed = 0
    # every setting of the folder but the warm flag reaches the task
    assert set(spec.system()) - {"warm"} == {f.name for f in dataclasses.fields(TaskSpec)} - {
        "pressure", "sample"}
    assert spec.pressures == (20.0, 2.0) and spec.tasks()[:2] == [(20.0, 0), (20.0, 1)]


def test_protocols_are_the_inflation_ones():
    assert SweepSpec.protocol == SYSTEM_DEFAULTS["protocol"] == PROTOCOLS[0]
    for p in PROTOCOLS:
        assert SweepSpec(n=10, pressures=(1.0,), protocol=p).task(1.0, 0).protocol == p


@pytest.mark.parametrize("kw,name", [
    (dict(n=5), "n"), (dict(n=True), "n"), (dict(pressures=()), "pressures"),
    (dict(pressures=(1.0, -1.0)), "pressures"), (dict(samples=0), "samples"),
    (dict(force_tol=0.0), "force_tol"), (dict(by=1.5), "by"), (dict(protocol="x"), "protocol"),
    (dict(kn_wall=-1.0), "kn_wall"), (dict(bootstrap=10), "bootstrap"),
])
def test_spec_errors_name_the_parameter(kw, name):
    with pytest.raises(ParameterError) as exc:
        SweepSpec(**{"n": 300, "pressures": (1.0,), **kw})
    assert exc.value.name == name and str(exc.value).startswith(f"{name}: ")


def test_pressure_range():
    assert pressure_range(1, 100, 3) == (1.0, 10.0, 100.0)
    for args, name in (((-1, 2, 3), "lo"), ((1, 0, 3), "hi"), ((5, 1, 3), "lo/hi"), ((1, 5, 1), "count")):
        with pytest.raises(ParameterError) as exc:
            pressure_range(*args)
        assert exc.value.name == name
