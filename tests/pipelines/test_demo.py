"""The main job on a tiny live system plus the shipped large run(s)."""

import json

from screening.cli.main import main
from screening.pipelines.demo import shipped_large_runs


def test_demo_end_to_end(tmp_path, capsys):
    out = tmp_path / "demo"
    code = main(["demo", "--out", str(out), "--n", "200", "--pressures", "20", "5",
                 "--bootstrap", "200", "--json"])
    assert code == 0
    s = json.loads(capsys.readouterr().out)
    assert s == json.loads((out / "summary.json").read_text())
    assert len(s["live"]["rows"]) == 2
    assert s["live"]["source"] == "computed now on this machine"
    assert len(s["large"]["rows"]) == len(shipped_large_runs()) >= 1
    for r in s["large"]["rows"]:
        assert r["n"] >= 45000 and r["source"].startswith("shipped run")
    assert s["figures"]["fig1_fig2_fig4_from"] == "large"
    names = {p.rsplit("/", 1)[-1] for p in s["figures"]["files"]}
    assert names == {f"fig{i}_{n}.{e}" for i, n in enumerate(
        ["maps", "profiles", "kappa", "dipole", "sketch"], start=1) for e in ("png", "pdf")}
    text = (out / "summary.txt").read_text()
    assert "live (computed now" in text and "large (shipped" in text
    # every κ² is shown with its error bar
    assert text.count("±") == 2 * (len(s["live"]["rows"]) + len(s["large"]["rows"]))
