"""KappaResult (screening.analysis.kappa.result): JSON layout, typed blocks, frozen."""

import dataclasses
import json

import numpy as np
import pytest

from screening.analysis import kappa as K
from screening.analysis.coarse import RadialProfile
from screening.analysis.kappa.blocks import DipoleBlock, FitBlock, ScanEntry, SceneBlock, Selection
from screening.analysis.kappa.graded_block import GradedBlock
from screening.analysis.kappa.result import PROFILE_KEYS
from screening.analysis.kappa.synthetic import binned_sums, default_binning, scene_for
from screening.provenance import _jsonable
from tests.analysis.kappa.test_kappa_estimator import FAST, RADII, run
from tests.synthetic import inflation

TOP = ["model", "kappa", "kappa2", "kappa2_err", "kappa_err", "p_value", "best_model",
       "goodness_p", "fit", "dipole", "combined", "sectors", "range_scan", "node_scan",
       "profile", "scene", "selection", "fe_check", "graded", "options", "rule", "r_in",
       "r_out", "d0", "n_particles", "rotation_removed"]
# keys added later (issue 26) follow, so that the fixed ones keep their order
TOP += ["warnings", "resolution"]


@pytest.fixture(scope="module")
def binned():
    r_in, r_out = scene_for(45000)
    fine, group = default_binning(r_in, r_out)
    e, s, fs = binned_sums(0.02**2, 45000, r_in, r_out, fine, group, seed=1)
    return K.analyse_binned(e, s, fine, fs, r_in=r_in, r_out=r_out,
                            options=K.KappaOptions(fe_check=False))


@pytest.fixture(scope="module")
def particles():
    x, xa = inflation(0.023**2, n=4000, seed=2)
    opts = dataclasses.replace(FAST, exclude_layers=(0.0, 5.0), node_offsets=(-1.0, 1.0))
    return K.estimate_kappa(x, xa - x, **RADII, options=opts)


def test_result_to_dict_is_json():
    res = run(*inflation(0.023**2, n=20000, seed=2))
    d = json.loads(json.dumps(res.to_dict()))
    for key in ("model", "kappa", "kappa2", "kappa2_err", "fit", "dipole", "combined",
                "sectors", "range_scan", "node_scan", "profile", "scene", "r_in", "r_out"):
        assert key in d
    assert d["kappa2"] == res.kappa2 and d["r_out"] == 172.0
    with pytest.raises(Exception):
        res.model = "elastic"  # frozen


def test_to_dict_keys_and_their_order(binned, particles):
    for res in (binned, particles):
        assert list(res.to_dict()) == TOP
    d = binned.to_dict()
    assert d["selection"] == {} and d["n_particles"] is None and d["rotation_removed"] is None
    assert list(d["profile"]) == list(PROFILE_KEYS)
    assert list(d["options"]) == [f.name for f in dataclasses.fields(K.KappaOptions)]
    p = particles.to_dict()
    assert p["n_particles"] == particles.selection.analysed
    assert p["rotation_removed"] == p["selection"]["rotation_removed"]
    assert [list(s)[:2] for s in p["range_scan"]] == [["r_min", "exclude_layers"]] * 2
    assert [list(s)[:2] for s in p["node_scan"]] == [["r_out", "offset_layers"]] * 2


def test_the_blocks_are_typed_and_their_dicts_are_the_json(particles):
    res = particles
    assert isinstance(res.fit, FitBlock) and isinstance(res.dipole, DipoleBlock)
    assert isinstance(res.scene, SceneBlock) and isinstance(res.selection, Selection)
    assert isinstance(res.graded, GradedBlock) and isinstance(res.profile, RadialProfile)
    assert all(isinstance(s, ScanEntry) for s in res.range_scan + res.node_scan)
    d = res.to_dict()
    for key in ("fit", "dipole", "combined", "sectors", "scene", "selection", "graded"):
        assert d[key] == _jsonable(getattr(res, key).to_dict()), key
        assert list(d[key]) == list(getattr(res, key).to_dict()), key
    assert d["range_scan"] == _jsonable([s.to_dict() for s in res.range_scan])
    assert d["profile"]["edges"] == res.profile.edges.tolist()
    assert res.fit.kappa2 == d["fit"]["kappa2"] and res.fit.amplitude == d["fit"]["amplitude"]


def test_the_record_and_its_blocks_are_frozen(binned):
    with pytest.raises(dataclasses.FrozenInstanceError):
        binned.fit = None
    with pytest.raises(dataclasses.FrozenInstanceError):
        binned.fit.kappa2 = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        binned.sectors.rows[0].kappa2 = 0.0
    assert isinstance(binned.sectors.rows, tuple) and isinstance(binned.range_scan, tuple)


def test_graded_false_gives_an_empty_graded_dict():
    r_in, r_out = scene_for(45000)
    fine, group = default_binning(r_in, r_out)
    e, s, fs = binned_sums(0.0, 45000, r_in, r_out, fine, group, seed=2)
    res = K.analyse_binned(e, s, fine, fs, r_in=r_in, r_out=r_out,
                           options=K.KappaOptions(fe_check=False, graded=False))
    assert res.graded is None and res.to_dict()["graded"] == {}
    assert np.isfinite(res.to_dict()["fit"]["kappa2"])
