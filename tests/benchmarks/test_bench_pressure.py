"""The scaling report of bench_pressure merges this run's rows with the committed large-N
packings without counting a packing twice."""

import json

from benchmarks import record
from benchmarks.perf import bench_pressure as B


def test_all_sizes_takes_this_runs_row_over_a_committed_one_and_adds_the_80k_targets():
    targets = {r["key"]: r for r in json.loads((record.RESULTS / "particles_targets.json").read_text())}
    mine = {"n": 20000, "target_pressure": 0.4, "seed": 1, "prepare": "search", "force_evaluations": 7,
            "wall_time_s": 1.0}
    every = B._all_sizes([mine])
    at = [r for r in every if (r["n"], r["target_pressure"], r["prepare"], r["seed"]) == (20000, 0.4, "search", 1)]
    assert at == [{**mine, "source": "this run"}]
    p80 = [r for r in every if (r["n"], r["target_pressure"], r["prepare"]) == (80000, 0.4, "pressure")]
    assert [r["force_evaluations"] for r in p80] == [targets["pack80k-pressure"]["force_evaluations"]]
    # the group's preparations are another ensemble: never among the search's rows
    packings = json.loads((record.RESULTS / "protocols" / "packings.json").read_text())
    group = {v["force_evaluations"] for k, v in packings.items() if k.endswith(("_group", "_group-fast"))}
    assert not group & {r["force_evaluations"] for r in every if r["source"] == "protocols/packings.json"}
    lines, fits = B._all_sizes_lines([mine])
    assert set(fits) == {"0.4/search", "0.4/pressure", "20/search", "20/pressure"}
