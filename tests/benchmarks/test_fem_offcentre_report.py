"""benchmarks.perf.fem_offcentre_report: merging runs (splits and reruns) and the
stored report against its record."""

import json

from benchmarks import record
from benchmarks.perf.fem_offcentre_report import lines, merge


def _row(label, ratio):
    cell = {"screening": {"l2_rel": 1e-5, "tol_met": True, "estimate": 2e-5},
            "ratio": ratio, "cpu_ratio": ratio}
    return {"label": label, "tols": {"0.0001": cell}}


def test_a_rerun_replaces_its_rows_and_leaves_its_earlier_run():
    first = {"rows": [_row("issue 0", 2.0), _row("seed 31 #2", 14.0)],
             "loadavg_before": [1.0], "loadavg_after": [2.0]}
    split = {"rows": [_row("seed 31 #1", 1.0)], "loadavg_before": [3.0]}
    rerun = {"rows": [_row("seed 31 #2", 0.9)], "loadavg_before": [4.0]}
    d = merge([first, split, rerun])
    assert [r["label"] for r in d["rows"]] == ["issue 0", "seed 31 #1", "seed 31 #2"]
    assert d["rows"][2]["tols"]["0.0001"]["ratio"] == 0.9
    assert [r["scenes"] for r in d["runs"]] == [["issue 0"], ["seed 31 #1"], ["seed 31 #2"]]
    assert d["summary"]["0.0001"]["ratio_median"] == 1.0
    # a merged record merges again with its own runs kept
    again = merge([d])
    assert again["runs"] == d["runs"] and again["rows"] == d["rows"]


def test_the_stored_report_is_what_the_stored_record_renders_to():
    d = json.loads((record.RESULTS / "fem_offcentre.json").read_text())
    text = (record.RESULTS / "fem_offcentre.md").read_text()
    assert "\n".join(lines(d)) in text
    assert d["summary"]["0.0001"]["scenes"] >= 30
