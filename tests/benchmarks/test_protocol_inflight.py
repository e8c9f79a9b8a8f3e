"""benchmarks.studies.protocol_inflight: the folders are arguments, not module state
(the full round trip, checkpoint → snapshot → rest, is in tests/particles/test_protocols.py)."""

import json

from benchmarks.studies import protocol_inflight as F
from benchmarks.studies import protocols


def test_nothing_in_flight(tmp_path):
    out, work = tmp_path / "out", tmp_path / "work"
    work.mkdir()
    assert F.inflight_record(out) == {}
    assert F.inflight(out, work) == out / "inflight.json"
    assert F.rest(out, work) == out / "inflight.json"
    assert not (out / "inflight.json").exists()


def test_the_study_passes_its_own_folders(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "inflight.json").write_text(json.dumps({"run": [{"step": 5}]}))
    monkeypatch.setattr(protocols, "OUT", out)
    monkeypatch.setattr(protocols, "WORK", tmp_path / "absent")
    assert protocols._inflight_record() == {"run": [{"step": 5}]}
    assert protocols.rest() == out / "inflight.json"  # no work folder: nothing to relax
