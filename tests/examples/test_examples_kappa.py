import pytest

from tests.examples.test_examples_theory import EXAMPLES, load


def test_kappa_synthetic_example_recovers_kappa(capsys):
    res = load("kappa_synthetic").main()
    assert res.kappa == pytest.approx(0.023, rel=0.02)
    assert res.scene.centre == pytest.approx([172.0, 172.0], abs=0.05)  # box corner at 0
    assert "verdict: screened" in capsys.readouterr().out


def test_kappa_lammps_dump_example_reads_the_dump_and_recovers_kappa(capsys, monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))  # as for `python examples/kappa_lammps_dump.py`
    res = load("kappa_lammps_dump").main()
    assert res.model == "screened" and res.kappa == pytest.approx(0.023, rel=0.03)
    out = capsys.readouterr().out
    assert "read 40000 atoms (columns c_MyDisp, frame 0 of 1, timestep 1000)" in out
    # the paper's kappa (kappa r_out = 4) is well inside what 40 000 particles resolve
    assert res.resolution.kappa_detectable < 0.023 and not res.resolution.inconclusive


def test_kappa_pooled_example_pools_four_samples_and_flags_a_shifted_fifth(capsys):
    agree, disagree = load("kappa_pooled").main()
    k2 = (2.0 / 86.0) ** 2
    assert agree.model == "screened" and abs(agree.kappa2 - k2) < 3 * agree.kappa2_err
    assert not agree.heterogeneous
    assert agree.kappa2_err < min(s.kappa2_err for s in agree.samples)
    assert disagree.heterogeneous and disagree.kappa2_err > disagree.kappa2_err_within
    assert "samples DISAGREE" in capsys.readouterr().out
