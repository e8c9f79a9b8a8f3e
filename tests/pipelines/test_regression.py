"""Regression: a stored small reference run (N = 1000, P = 20) against a fresh one.

The packing is chaotic in floating point, so a different machine or library version may
give a different packing from the same seed; the comparison is statistical: every bin of
the radial profile within 4 combined standard errors (and the χ² over bins not too
large), φ and Z within the sample-to-sample spread, an elastic verdict, and a screened
one once a known κ is injected into the run's own noise.  A change that
moves the physics (force law, pressure definition, inflation, r_in rule, estimators)
fails it.  Regenerate deliberately with ``python -m tests.pipelines.test_regression``.
"""

import json
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).parents[1] / "data" / "reference_N1000.json"
SETTINGS = dict(n=1000, pressure=20.0, seed=0)


INJECTED_KAPPA2 = 0.12**2  # kappa r_out ≈ 2.2: far below the first resonance (≈ 0.26)


def compute(folder):
    from screening.particles.inflation.driver import inflate
    from screening.particles.inflation.params import InflateParams
    from screening.analysis.kappa import (KappaOptions, estimate_kappa, inject_screened, read_inflation)
    from screening.particles.packing.driver import pack
    from screening.particles.packing.params import PackParams

    ps = pack(PackParams(**SETTINGS), folder, progress=None)
    inflate(folder, InflateParams(), progress=None)
    # the stored profile keeps every disk and the range r_in + 2.2 .. r_out - 1
    d = read_inflation(folder, exclude_rattlers=False)
    opts = KappaOptions(bootstrap=200, fe_check=False, bins=8, exclude_layers=(), node_offsets=(),
                        r_min=d.r_in + 2.2, r_max=d.r_out - 1.0)
    scene = dict(r_in=d.r_in, r_out=d.r_out, centre=d.centre, d0=d.d0, options=opts)
    k = estimate_kappa(d.positions, d.displacements, **scene)
    x_after = inject_screened(d.positions, d.positions + d.displacements, d.r_in, d.r_out,
                              k.fit.amplitude["elastic"], INJECTED_KAPPA2)
    inj = estimate_kappa(d.positions, x_after - d.positions, **scene)
    return {"settings": SETTINGS, "phi": ps["phi"], "z": ps["z"], "pressure": ps["pressure"],
            "r_in": d.r_in, "r_out": d.r_out, "d0": d.d0, "model": k.model,
            "kappa2_fit": k.fit.kappa2, "kappa2_dipole": k.dipole.kappa2,
            "chi2_dof": k.fit.chi2_dof, "profile": k.to_dict()["profile"],
            "injected": {"kappa2": INJECTED_KAPPA2, "model": inj.model,
                         "kappa2_fit": inj.fit.kappa2, "kappa2_fit_err": inj.fit.kappa2_err}}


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
    # The run is elastic (either form); at N = 1000 a screened verdict would be a false
    # positive of the calibrated rule (rate alpha = 1 %).
    assert fresh["model"] in ("elastic", "elastic_compliant")


def test_injected_screening_is_detected_in_the_runs_own_noise(fresh):
    """The same run with A (Eq. 2 - Eq. 1) added: the verdict must turn screened and the
    fit recover the injected κ² within 3 bootstrap errors."""
    inj = fresh["injected"]
    assert inj["model"] == "screened"
    assert inj["kappa2_fit"] == pytest.approx(inj["kappa2"], abs=3 * inj["kappa2_fit_err"])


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
