"""benchmarks.perf.particles_targets: the targets' record is keyed and resumable."""

import json

from benchmarks import record
from benchmarks.perf import particles_targets as T


def test_a_target_rerun_replaces_its_record(tmp_path, monkeypatch):
    monkeypatch.setattr(record, "RESULTS", tmp_path)
    monkeypatch.setattr(T, "TARGETS_JSON", tmp_path / "particles_targets.json")
    assert T._target_done() == []
    T._target_save({"key": "pack80k", "measured_s": 10.0})
    T._target_save({"key": "step45k", "measured_s": 5.0})
    T._target_save({"key": "pack80k", "measured_s": 7.0, "finished": False})
    recs = json.loads((tmp_path / "particles_targets.json").read_text())
    assert [(r["key"], r["measured_s"]) for r in recs] == [("step45k", 5.0), ("pack80k", 7.0)]


def test_every_target_is_named_once():
    keys = [t[0] for t in T.TARGETS]
    assert len(keys) == len(set(keys)) and {"pack80k", "step45k-sweep", "damped45k-sweep"} <= set(keys)
