import pytest

from .test_examples_theory import load


def test_kappa_synthetic_example_recovers_kappa(capsys):
    kappa = load("kappa_synthetic").main()
    assert kappa == pytest.approx(0.023, rel=0.02)
    assert "verdict: screened" in capsys.readouterr().out
