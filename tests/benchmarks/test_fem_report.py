"""benchmarks.perf.fem_report: fem.md from the benchmark's record."""

import json

from benchmarks import record
from benchmarks.perf.bench_fem import REPEAT
from benchmarks.perf.fem_report import markdown


def test_the_stored_report_is_what_the_stored_record_renders_to():
    res = json.loads((record.RESULTS / "fem.json").read_text())
    assert markdown(res, REPEAT) == (record.RESULTS / "fem.md").read_text()


def test_a_failed_hard_case_is_reported_as_such():
    res = json.loads((record.RESULTS / "fem.json").read_text())
    case = next(r for r in res["hard"] if "radial" in r)
    case["fem2d"] = {"tol": 1e-9, "failed": "tol out of reach"}
    assert f"| {case['case']} |" in markdown(res, REPEAT)
    assert "| 1e-09 | — | — | — | failed: tol out of reach | — |" in markdown(res, REPEAT)
