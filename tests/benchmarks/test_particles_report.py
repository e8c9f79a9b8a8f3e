"""benchmarks.perf.particles_report: particles.md and particles.png from records alone."""

import pytest

from benchmarks import record
from benchmarks.perf import particles_report as R

LOAD = {"loadavg_before": [1.0, 1.0, 1.0], "loadavg_after": [2.0, 2.0, 2.0]}


def _pack(section, n, p, evals, wall):
    return {"section": section, "n": n, "target_pressure": p, "method": "fire", "engine": "native",
            "pressure": p, "pressure_wall": p, "fmax": 1e-7, "force_evaluations": evals, "wall_time_s": wall,
            "stages": 3, "atom_evals_per_s": n * evals / wall, **LOAD}


@pytest.fixture
def results(tmp_path, monkeypatch):
    monkeypatch.setattr(record, "RESULTS", tmp_path)
    monkeypatch.setattr(R, "TARGETS_JSON", tmp_path / "particles_targets.json")
    return tmp_path


def test_render_writes_every_section_it_has_records_for(results):
    recs = [{"section": "cost", "n": 20000, "engine": "lj/cut 2.5 (reference)", "method": None,
             "ms_per_eval": 2.0, "force_rel_error": None, **LOAD},
            {"section": "cost", "n": 20000, "engine": "gran", "method": "fire-gran", "boundary": "callback",
             "ms_per_eval": 4.0, "force_rel_error": 1e-14, **LOAD},
            _pack("methods", 2000, 0.4, 1000, 10.0),
            _pack("scaling", 5000, 0.4, 10_000, 50.0), _pack("scaling", 20000, 0.4, 80_000, 800.0),
            _pack("scaling", 5000, 3.0, 5000, 20.0),
            {"section": "omp", "n": 20000, "threads": 2, "ms_per_eval": 1.5, **LOAD}]
    R.render({"versions": {"screening": "x"}, "records": recs})
    md = (results / "particles.md").read_text()
    assert "| 20000 | gran | 4.00 | 2.00 | 1.00 | 1.0e-14 | 1.0 |" in md
    assert "## Full `pack` runs per method" in md and "## Same state relaxed" not in md
    assert "N = 80 000, P = 0.4 **extrapolated**" in md and "N^1.50" in md
    assert "| 20000 | 2 | 1 | 1.500 | 1.00 |" in md
    assert "Issue 12's targets" not in md
    assert (results / "particles.png").stat().st_size > 1000


def test_load_db_is_empty_before_the_first_record(results, monkeypatch):
    monkeypatch.setattr(R, "JSON_PATH", results / "particles.json")
    assert R.load_db()["records"] == []
