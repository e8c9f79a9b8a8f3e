import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_theory_profile_example_recovers_kappa(capsys):
    kappa = load("theory_profile").main()
    assert kappa == pytest.approx(0.023, rel=1e-12)
    assert "d_r < 0" in capsys.readouterr().out
