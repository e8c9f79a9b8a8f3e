import pytest

from tests.examples.test_examples_theory import load


def test_kappa_injection_example_recovers_the_papers_kappa_in_real_noise(capsys):
    res = load("kappa_injection").main(kappas=(0.023,))[0.023]
    assert res.model == "screened"
    assert res.fit.kappa2 == pytest.approx(0.023**2, abs=3 * res.fit.kappa2_err)
    assert "injected kappa = 0.023" in capsys.readouterr().out
