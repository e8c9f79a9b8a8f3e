"""`screening pack` / `screening inflate` CLI contract."""

import json

import pytest

from screening.cli.main import main


def test_pack_and_inflate_json(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["pack", "--n", "80", "--pressure", "10", "--seed", "1", "--out", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    r = json.loads(cap.out)  # exactly one JSON object on stdout
    for k in ["n", "pressure", "pressure_wall", "fmax", "phi", "z", "force_evaluations", "wall_time_s", "dir"]:
        assert k in r, k
    assert r["n"] == 80 and r["dir"] == str(out) and r["fmax"] < 1e-6
    assert "stage" in cap.err  # progress went to stderr
    assert main(["inflate", str(out), "--json", "--quiet"]) == 0
    r2 = json.loads(capsys.readouterr().out)
    for k in ["d0", "pressure_after", "fmax", "force_evaluations", "wall_time_s"]:
        assert k in r2, k


@pytest.mark.parametrize("argv", [
    ["pack", "--n", "5", "--pressure", "10", "--out", "X"],
    ["pack", "--n", "100", "--pressure", "-1", "--out", "X"],
    ["pack", "--n", "100", "--pressure", "nan", "--out", "X"],
])
def test_bad_pack_input_exit_2_one_line(tmp_path, capsys, argv):
    argv = [a if a != "X" else str(tmp_path / "o") for a in argv]
    try:
        code = main(argv)
    except SystemExit as e:  # argparse-level rejection
        code = e.code
    assert code == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_param_error_exit_2(tmp_path, capsys):
    assert main(["pack", "--n", "5", "--pressure", "10", "--out", str(tmp_path / "o"), "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "n:" in err
    assert not (tmp_path / "o").exists()


def test_inflate_without_packing(tmp_path, capsys):
    assert main(["inflate", str(tmp_path), "--json"]) == 2
    assert "no finished packing" in capsys.readouterr().err


def test_mpiexec_two_ranks_same_packing(tmp_path):
    """`mpiexec -n 2` (the mpich wheel's) gives the serial packing; rank 0 alone speaks."""
    import subprocess
    import sys
    from pathlib import Path

    from screening.particles.lammps.runtime import mpiexec

    exe = str(Path(sys.executable).with_name("screening"))
    args = ["pack", "--n", "100", "--pressure", "10", "--seed", "1", "--json", "--quiet"]
    ser = subprocess.run([exe, *args, "--out", str(tmp_path / "s")], capture_output=True, text=True, check=True)
    par = subprocess.run([mpiexec(), "-n", "2", exe, *args, "--out", str(tmp_path / "p")],
                         capture_output=True, text=True, check=True, timeout=300)
    assert len(par.stdout.strip().splitlines()) == 1
    a, b = json.loads(ser.stdout), json.loads(par.stdout)
    assert b["pressure"] == pytest.approx(a["pressure"], rel=1e-6)
    assert b["fmax"] < 1e-6


def test_mpiexec_two_ranks_damped_inflation_passes_its_checkpoints(tmp_path):
    """`mpiexec -n 2` through a step-damped inflation long enough to checkpoint (past
    20 000 steps): every rank gathers the velocities the checkpoint saves (a gather on
    the root alone left the ranks in different collectives and the run hung), and the
    result is the serial one's state."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    from screening.particles.lammps.runtime import mpiexec

    exe = str(Path(sys.executable).with_name("screening"))
    subprocess.run([exe, "pack", "--n", "600", "--pressure", "0.4", "--seed", "3", "--quiet",
                    "--out", str(tmp_path / "s")], capture_output=True, text=True, check=True)
    shutil.copytree(tmp_path / "s", tmp_path / "p")
    args = ["inflate", "--protocol", "step-damped", "--handover", "0", "--json", "--quiet"]
    ser = subprocess.run([exe, *args, str(tmp_path / "s")], capture_output=True, text=True, check=True)
    par = subprocess.run([mpiexec(), "-n", "2", exe, *args, str(tmp_path / "p")],
                         capture_output=True, text=True, check=True, timeout=300)
    a, b = json.loads(ser.stdout), json.loads(par.stdout)
    assert a["damped_steps"] > 20_000  # it passed at least one checkpoint
    # both passed a checkpoint (the trajectories differ in the last digits: two ranks sum
    # the forces in another order) and end in the same balanced state
    assert a["damped_steps"] > 20_000 and b["damped_steps"] > 20_000
    assert b["pressure_after"] == pytest.approx(a["pressure_after"], rel=1e-6)
    assert b["fmax"] < 1e-6
