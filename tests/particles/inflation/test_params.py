"""Inflation parameters: validated before any work; the identity of a state."""

import pytest

from screening.errors import ParameterError
from screening.particles.inflation import params as inflation_params
from screening.particles.inflation.params import InflateParams, legacy_identity
from screening.particles.lammps import input as li


def test_params_are_validated_before_any_work():
    with pytest.raises(ParameterError, match="protocol"):
        InflateParams(protocol="one-step").validated()
    with pytest.raises(ParameterError, match="stages"):
        InflateParams(protocol="step-damped", stages=3).validated()
    with pytest.raises(ParameterError, match="dt"):
        InflateParams(protocol="step-fire", dt=1e-3).validated()
    with pytest.raises(ParameterError, match="handover"):
        InflateParams(protocol="step-damped", handover=2.0).validated()
    with pytest.raises(ParameterError, match="kn_wall"):
        InflateParams(kn_wall=-1.0).validated()
    # one FIRE stage is step-fire whatever it is called: one identity per state
    assert InflateParams(stages=1).validated().protocol == "step-fire"
    v = InflateParams(protocol="step-damped").validated()
    assert (v.stages, v.dt, v.handover) == (1, li.DAMPED_DT, inflation_params.DEFAULT_HANDOVER)


def test_identity_of_a_damped_run_names_its_dynamics():
    v = InflateParams(protocol="step-damped", dt=2e-3, handover=0.0).validated()
    ident = v.identity(1e-6, 4e5)
    assert ident == {"protocol": "step-damped", "by": 0.25, "stages": 1, "force_tol": 1e-6, "kn_wall": 4e5,
                     "dt": 2e-3, "viscous": 0.9, "gamma_n": 500.0, "handover": 0.0,
                     "handover_pressure": "min(before, current)"}
    assert list(InflateParams().validated().identity(1e-6, 2e5)) == ["protocol", "by", "stages", "force_tol",
                                                                      "kn_wall"]


def test_legacy_identity_is_fire_in_the_packings_wall():
    assert legacy_identity({"by": 0.25, "stages": 5, "force_tol": 1e-6}, 2e5) == {
        "protocol": "staged-fire", "by": 0.25, "stages": 5, "force_tol": 1e-6, "kn_wall": 2e5}
    assert legacy_identity({"by": 0.25, "stages": 1, "force_tol": 1e-6}, 2e5)["protocol"] == "step-fire"
    recorded = {"protocol": "step-damped", "by": 0.1}
    assert legacy_identity(recorded, 2e5) is recorded
