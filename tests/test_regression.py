"""Regression: a stored small reference run (N = 1000, P = 20) against a fresh one.

The packing is chaotic in floating point, so a different machine or library version may
give a different packing from the same seed; the comparison is statistical: every bin of
the radial profile within 4 combined standard errors (and the χ² over bins not too
large), φ and Z within the sample-to-sample spread, the same screened-or-not verdict.  A change that
moves the physics (force law, pressure definition, inflation, r_in rule, estimators)
fails it.  Regenerate deliberately with ``python -m tests.test_regression``.
"""

import json
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).parent / "data" / "reference_N1000.json"
SETTINGS = dict(n=1000, pressure=20.0, seed=0)


def compute(folder):
    from screening.inflation import InflateParams, inflate
    from screening.kappa import KappaOptions, estimate, load_inflation
    from screening.packing import PackParams, pack

    ps = pack(PackParams(**SETTINGS), folder, progress=None)
    inflate(folder, InflateParams(), progress=None)
    d = load_inflation(folder)
    k = estimate(d["x_before"], d["x_after"], d["r_in"], d["r_out"], d["d0"],
                 KappaOptions(bootstrap=50, fe_check=False, bins=8, exclude_layers=()))
    return {"settings": SETTINGS, "phi": ps["phi"], "z": ps["z"], "pressure": ps["pressure"],
            "r_in": d["r_in"], "r_out": d["r_out"], "d0": d["d0"], "model": k["model"],
            "kappa2_fit": k["fit"]["kappa2"], "kappa2_dipole": k["dipole"]["kappa2"],
            "chi2_dof": k["fit"]["chi2_dof"], "profile": k["profile"]}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    from screening.provenance import to_json

    return json.loads(to_json(compute(tmp_path_factory.mktemp("ref"))))


def test_scene_and_state_match_reference(fresh):
    ref = json.loads(REFERENCE.read_text())
    for key in ("r_in", "r_out", "d0"):
        assert fresh[key] == pytest.approx(ref[key], rel=1e-6)
    assert fresh["pressure"] == pytest.approx(ref["pressure"], rel=0.011)
    assert fresh["phi"] == pytest.approx(ref["phi"], abs=0.01)
    assert fresh["z"] == pytest.approx(ref["z"], abs=0.25)
    # Elastic (either form) or screened: the finer verdict may flip with the packing.
    assert (fresh["model"] == "screened") == (ref["model"] == "screened")


def test_profile_matches_reference(fresh):
    ref = json.loads(REFERENCE.read_text())
    a, b = fresh["profile"], ref["profile"]
    np.testing.assert_allclose(a["edges"], b["edges"], rtol=1e-9)
    z = (np.array(a["d_r"]) - np.array(b["d_r"])) / np.hypot(a["d_r_err"], b["d_r_err"])
    assert np.max(np.abs(z)) < 4, z
    assert np.mean(z**2) < 3, z


if __name__ == "__main__":
    import tempfile

    from screening.provenance import to_json, versions

    with tempfile.TemporaryDirectory() as tmp:
        result = compute(Path(tmp))
    result["versions"] = versions()
    REFERENCE.write_text(to_json(result, indent=1) + "\n")
    print(f"wrote {REFERENCE}: {result['model']}, phi {result['phi']:.4f}")
