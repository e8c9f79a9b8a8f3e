"""CLI contract of `screening profile` and `screening resonances`."""

import json
import subprocess
import sys

import numpy as np
import pytest

from screening.cli.main import main
from screening.continuum.resonances import resonances
from screening.continuum.theory import RadialSolution

PROFILE = ["profile", "--r-in", "5", "--r-out", "172", "--d0", "1.25"]


def run_cli(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_profile_json_contract(capsys):
    code, out, err = run_cli(capsys, PROFILE + ["--kappa", "0.023", "--r", "5", "50", "172",
                                                "--json"])
    assert code == 0 and err == ""
    data = json.loads(out)
    assert set(data) == {"r", "d", "divergence", "dipole_flux", "displacement_flux", "kappa2",
                         "load"}
    sol = RadialSolution(5, 172, 1.25, 0.023**2)
    r = np.array([5.0, 50.0, 172.0])
    assert data["r"] == [5.0, 50.0, 172.0]
    np.testing.assert_array_equal(data["d"], sol.displacement(r))
    np.testing.assert_array_equal(data["divergence"], sol.divergence(r))
    np.testing.assert_array_equal(data["dipole_flux"], sol.dipole_flux(r))
    np.testing.assert_array_equal(data["displacement_flux"], sol.displacement_flux(r))
    assert data["kappa2"] == 0.023**2 and data["load"] == "radial"
    assert data["d"][0] == 1.25 and data["d"][-1] == 0.0


def test_profile_kappa2_negative_and_rotation(capsys):
    code, out, _ = run_cli(capsys, PROFILE + ["--kappa2", "-0.0004", "--load", "rotation",
                                              "--r", "10", "--json"])
    data = json.loads(out)
    assert code == 0 and data["load"] == "rotation" and data["kappa2"] == -0.0004
    assert data["d"][0] == pytest.approx(
        float(RadialSolution(5, 172, 1.25, -0.0004, load="rotation").displacement(10.0)), rel=1e-15)
    assert data["divergence"] == [0.0] and data["dipole_flux"] == [0.0]


def test_profile_text_output(capsys):
    code, out, _ = run_cli(capsys, PROFILE + ["--kappa", "0", "--r", "5", "172"])
    assert code == 0 and "kappa^2 = 0" in out and "d_r" in out
    with pytest.raises(json.JSONDecodeError):
        json.loads(out)


def test_resonances_json_contract(capsys):
    code, out, err = run_cli(capsys, ["resonances", "--r-in", "5", "--r-out", "172", "--count",
                                      "4", "--json"])
    assert code == 0 and err == ""
    data = json.loads(out)
    assert set(data) == {"kappa"}
    np.testing.assert_array_equal(data["kappa"], resonances(5, 172, 4))


@pytest.mark.parametrize("argv,needle", [
    (PROFILE[:2] + ["0", "--r-out", "172", "--d0", "1", "--kappa", "0", "--r", "1"], "r_in"),
    (PROFILE[:2] + ["-2", "--r-out", "172", "--d0", "1", "--kappa", "0", "--r", "1"], "r_in"),
    (PROFILE[:2] + ["172", "--r-out", "172", "--d0", "1", "--kappa", "0", "--r", "172"], "r_in"),
    (PROFILE[:2] + ["200", "--r-out", "172", "--d0", "1", "--kappa", "0", "--r", "180"], "r_in"),
    (PROFILE + ["--kappa", "nan", "--r", "10"], "--kappa"),
    (PROFILE + ["--kappa2", "inf", "--r", "10"], "--kappa2"),
    (PROFILE[:6] + ["nan", "--kappa", "0", "--r", "10"], "--d0"),
    (PROFILE[:4] + ["inf", "--d0", "1", "--kappa", "0", "--r", "10"], "--r-out"),
    (PROFILE + ["--kappa", "0", "--r", "4"], "r: must lie in [r_in, r_out]"),
    (PROFILE + ["--kappa", "0", "--r", "10", "173"], "r: must lie in [r_in, r_out]"),
    (PROFILE + ["--kappa", "0", "--r", "nan"], "--r"),
    (PROFILE + ["--kappa", "0.01", "--kappa2", "1e-4", "--r", "10"], "exactly one"),
    (PROFILE + ["--r", "10"], "exactly one"),
    (PROFILE + ["--kappa", "-0.01", "--r", "10"], "--kappa: must be >= 0"),
    (PROFILE + ["--kappa", "0.02233458906506478", "--r", "10"], "resonance n=1"),
    (PROFILE + ["--kappa", "0", "--load", "shear", "--r", "10"], "--load"),
    (["resonances", "--r-in", "5", "--r-out", "172", "--count", "0"], "count"),
    (["resonances", "--r-in", "5", "--r-out", "172", "--count", "-3"], "count"),
    (["resonances", "--r-in", "5", "--r-out", "172", "--count", "two"], "--count"),
    (["resonances", "--r-in", "9", "--r-out", "3"], "r_in"),
])
def test_bad_input_is_one_line_on_stderr(capsys, argv, needle):
    with_json = argv + ["--json"]
    try:
        code = main(with_json)
    except SystemExit as exc:  # argparse-level errors
        code = exc.code
    out, err = capsys.readouterr()
    assert code != 0
    assert out == ""
    assert err.count("\n") == 1 and needle in err


def test_console_script_runs_in_a_subprocess():
    proc = subprocess.run([sys.executable, "-m", "screening", "resonances", "--r-in", "5",
                           "--r-out", "172", "--count", "1", "--json"],
                          capture_output=True, text=True, check=True)
    assert json.loads(proc.stdout)["kappa"][0] == pytest.approx(0.0223346, rel=1e-5)
    proc = subprocess.run([sys.executable, "-m", "screening", "resonances", "--r-in", "5",
                           "--r-out", "1", "--json"], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == "" and proc.stderr.count("\n") == 1
