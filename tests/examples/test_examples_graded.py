import pytest

from tests.examples.test_examples_theory import load


def test_kappa_graded_example_recovers_an_injected_soft_core_in_real_noise(capsys):
    """A soft core r_p = 40 injected into the shipped P = 50 run: kappa^2 < 0 fits it far
    better than Eq. 1, the two-zone model recovers r_p within its error and fits better
    still.  (The verdict itself, p = 0.017 with the scale-mixed rule, is not asserted.)"""
    tz = load("kappa_graded").main(measured=False)
    assert tz.r_p == pytest.approx(40.0, abs=3 * tz.r_p_err) and tz.r_p_err < 10
    assert tz.preferred and tz.chi2_dof < 3
    line = capsys.readouterr().out.splitlines()[-1]
    assert line.startswith("P = 50 with a core")
    eq1 = float(line.split("chi2/dof Eq. 1 ")[1].split(",")[0])
    loc = float(line.split("kappa^2 < 0 ")[1].split(",")[0])
    assert loc < 0.5 * eq1 and tz.chi2_dof < loc / 5, (eq1, loc, tz.chi2_dof)
