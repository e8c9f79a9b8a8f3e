"""benchmarks.record: the one writer of benchmark results."""

import json
import os
import subprocess
import sys

import pytest

from benchmarks import record


def test_root_and_results_are_the_checkout():
    assert (record.ROOT / "screening" / "__init__.py").exists()
    assert record.RESULTS == record.ROOT / "benchmarks" / "results"


def test_write_result_writes_json_and_markdown_side_by_side(tmp_path):
    data = {**record.header(), "rows": [1, 2]}
    out = record.write_result("x", data, ["# title", "", "text"], folder=tmp_path / "new")
    assert out == tmp_path / "new" / "x.json"
    assert json.loads(out.read_text())["rows"] == [1, 2]
    assert list(json.loads(out.read_text())) == ["machine", "versions", "rows"]
    assert (tmp_path / "new" / "x.md").read_text() == "# title\n\ntext\n"
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == ["x.json", "x.md"]  # no temporaries


def test_write_result_defaults_to_the_results_folder_at_call_time(tmp_path, monkeypatch):
    monkeypatch.setattr(record, "RESULTS", tmp_path)
    assert record.write_result("y", {}) == tmp_path / "y.json"


def test_write_result_without_markdown_and_a_string_report(tmp_path):
    record.write_result("only", [1], folder=tmp_path)
    assert not (tmp_path / "only.md").exists()
    record.write_markdown(tmp_path / "r.md", "no newline added")
    assert (tmp_path / "r.md").read_text() == "no newline added"


def test_machine_and_load_are_noted():
    m = record.machine()
    assert {"cpu", "cores", "loadavg", "python", "platform"} <= set(m)
    load = record.loadavg()
    assert load is None or len(load) == 3
    span = record.load_span([9.0, 8.0, 7.0])
    assert span["loadavg_before"] == [9.0, 8.0, 7.0] and list(span) == ["loadavg_before", "loadavg_after"]
    line = record.machine_line({"cpu": "CPU X", "cores": 2, "loadavg": [1.25, 1.0, 1.0]})
    assert line == "CPU X, 2 cores (load 1.2)"
    assert record.machine_line({"cpu": "CPU X", "cores": 2, "loadavg": None}) == "CPU X, 2 cores"


def test_table():
    assert record.table(["a", "b"], [(1, "x"), (2.5, "y")]) == [
        "| a | b |", "|---|---|", "| 1 | x |", "| 2.5 | y |"]


def test_child_env_lets_another_python_import_the_checkout(tmp_path):
    env = record.child_env(EXTRA="1")
    assert env["EXTRA"] == "1"
    assert env["PYTHONPATH"].split(os.pathsep)[0] == str(record.ROOT)
    out = subprocess.run([sys.executable, "-c", "import benchmarks.record as r; print(r.ROOT)"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, check=True).stdout
    assert out.strip() == str(record.ROOT)


@pytest.mark.parametrize("old", [None, "/somewhere"])
def test_child_env_keeps_an_existing_pythonpath(monkeypatch, old):
    if old is None:
        monkeypatch.delenv("PYTHONPATH", raising=False)
    else:
        monkeypatch.setenv("PYTHONPATH", old)
    parts = record.child_env()["PYTHONPATH"].split(os.pathsep)
    assert parts == [str(record.ROOT)] + ([old] if old else [])


def test_binomial_band_holds_its_level():
    from scipy import stats

    from benchmarks.record import binomial_band

    for n, p in ((500, 0.01), (500, 0.05), (1000, 0.6827), (300, 0.1587)):
        lo, hi = binomial_band(n, p)
        inside = stats.binom.cdf(hi, n, p) - stats.binom.cdf(lo - 1, n, p)
        assert inside >= 0.99
    assert binomial_band(500, 0.05) == [13, 38]
