"""The library names parameters, the CLI names flags (same messages as ever)."""

import pytest

from screening.cli.flags import as_flags, error_text
from screening.cli.main import main
from screening.errors import ParameterError
from screening.pipelines.sweep.run import open_sweep
from screening.pipelines.sweep.spec import SweepSpec


def test_as_flags_renames_only_mapped_parameters():
    with pytest.raises(ParameterError) as exc:
        with as_flags({"n": "--n"}):
            raise ParameterError("n", "must be >= 10")
    assert (exc.value.name, str(exc.value), exc.value.message) == ("--n", "--n: must be >= 10",
                                                                    "must be >= 10")
    other = ParameterError("method", "unknown")
    with pytest.raises(ParameterError) as exc:
        with as_flags({"n": "--n"}):
            raise other
    assert exc.value is other
    assert error_text(ParameterError("out", "x is a file")) == "--out: x is a file"
    assert error_text(ParameterError("DIR", "no tasks")) == "DIR: no tasks"


@pytest.mark.parametrize("call,name,argv,flag", [
    (lambda tmp: SweepSpec(n=5, pressures=(1.0,)), "n",
     ["--n", "5", "--pressures", "1"], "--n"),
    (lambda tmp: open_sweep(SweepSpec(n=300, pressures=(1.0,)), tmp / "x", omp_threads=0),
     "omp_threads", ["--n", "300", "--pressures", "1", "--omp-threads", "0"], "--omp-threads"),
    (lambda tmp: open_sweep(SweepSpec(n=300, pressures=(1.0,)), tmp / "x", workers=0),
     "workers", ["--n", "300", "--pressures", "1", "--workers", "0"], "--workers"),
])
def test_library_raises_the_name_cli_prints_the_flag(call, name, argv, flag, tmp_path, capsys,
                                                     monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ParameterError) as exc:
        call(tmp_path)
    assert exc.value.name == name
    assert main(["sweep", *argv, "--out", "x"]) == 2
    assert capsys.readouterr().err == f"screening sweep: error: {flag}: {exc.value.message}\n"


def test_runfolder_out_prints_as_out(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    assert main(["pack", "--n", "300", "--pressure", "1", "--out", str(tmp_path / "f")]) == 2
    assert capsys.readouterr().err == (f"screening pack: error: --out: {tmp_path / 'f'} exists and "
                                       "is not a folder\n")


def test_demo_prints_the_sweep_flags(tmp_path, capsys):
    assert main(["demo", "--n", "5", "--out", str(tmp_path / "d")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        "screening demo: error: --n: must be an integer >= 10, got 5")


def test_a_task_s_own_error_keeps_its_parameter_name(tmp_path, capsys):
    """--method is passed through to the packing, which checks it: that error names the
    packing's parameter, as it always has (only the sweep's own checks print flags)."""
    sweep = open_sweep(SweepSpec(n=300, pressures=(1.0,), method="bogus"), tmp_path / "lib")
    with pytest.raises(ParameterError) as exc:
        sweep.run()
    assert exc.value.name == "method"
    assert main(["sweep", "--n", "300", "--pressures", "1", "--method", "bogus",
                 "--out", str(tmp_path / "cli")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == f"screening sweep: error: {exc.value}"
    assert str(exc.value).startswith("method: must be one of")
