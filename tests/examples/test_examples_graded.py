import pytest

from tests.examples.test_examples_theory import load


def test_kappa_graded_example_recovers_an_injected_soft_core_in_real_noise(capsys):
    """A soft core r_p = 40 injected into the shipped P = 50 run: the verdict reads it as
    kappa^2 < 0, the two-zone model recovers r_p within its error and fits far better."""
    tz = load("kappa_graded").main(measured=False)
    assert tz.r_p == pytest.approx(40.0, abs=3 * tz.r_p_err) and tz.r_p_err < 10
    assert tz.preferred and tz.chi2_dof < 3
    out = capsys.readouterr().out
    assert "injected: verdict localised" in out
