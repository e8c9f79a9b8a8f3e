from tests.examples.test_examples_theory import load


def test_pressure_sweep_example(tmp_path, capsys):
    phi = load("pressure_sweep").main(out=tmp_path / "s", n=200, pressures=(20.0, 5.0),
                                      bootstrap=200, fe_check=False)
    assert 0.78 < phi < 0.9  # above jamming (φ_J ≈ 0.84 in the bulk; walls lower it)
    assert "fig3_kappa.png" in capsys.readouterr().out
