"""The typed blocks of KappaResult (screening.analysis.kappa.blocks, graded_block): key
order and optional keys of to_dict, nesting, frozen records."""

import dataclasses
import math

import numpy as np
import pytest

from screening.analysis.kappa.blocks import (Block, Combined, FECheck, Heterogeneity, Rotation,
                                             ScanEntry, SceneBlock, SectorRow, SectorTable,
                                             Selection, plain)
from screening.analysis.kappa.graded_block import GradedBlock, GradedTest

SCAN = dict(model="screened", score=0.001, p_value=0.001, kappa2=1e-4, kappa2_best_family=1e-4,
            kappa_model="screened", goodness_p=0.5, chi2_dof={"elastic": 3.0})


def test_scan_entries_put_what_changed_first_and_leave_out_the_rest():
    rng = ScanEntry(r_min=7.0, exclude_layers=5.0, **SCAN).to_dict()
    node = ScanEntry(r_out=171.0, offset_layers=-1.0, **SCAN).to_dict()
    assert list(rng) == ["r_min", "exclude_layers", *SCAN]
    assert list(node) == ["r_out", "offset_layers", *SCAN]
    assert ScanEntry(r_min=7.0, exclude_layers=0.0, **SCAN).to_dict()["exclude_layers"] == 0.0


def test_scene_block_has_the_particle_keys_only_with_particles():
    bare = SceneBlock(r_in=5.0, r_out=172.0, d0=None, range=[7.0, 171.0])
    assert bare.to_dict() == {"r_in": 5.0, "r_out": 172.0, "d0": None, "range": [7.0, 171.0]}
    full = dataclasses.replace(bare, centre=[0.0, 0.0], centre_rule="given", spacing=1.0)
    assert list(full.to_dict()) == ["r_in", "r_out", "d0", "range", "centre", "centre_rule",
                                    "spacing"]


def test_nested_blocks_become_nested_dicts():
    sel = Selection(given=10, masked_out=1, in_annulus=9, analysed=9, in_range=8,
                    rotation_removed=Rotation(angle=0.01, mean_d_theta=0.0))
    d = sel.to_dict()
    assert d["rotation_removed"] == {"angle": 0.01, "mean_d_theta": 0.0,
                                     "fitted_on": "particles inside [r_in, r_out]"}
    row = SectorRow(sector=0, theta_deg=[-180.0, -157.5], kappa2=1e-4,
                    residual_chi2_per_bin=1.0, count=5, residual_relative=1.0)
    table = SectorTable(global_kappa_model="screened", residual_model="screened", rows=(row,),
                        heterogeneity=Heterogeneity(chi2_dof=1.1))
    out = table.to_dict()
    assert list(out) == ["kappa_model", "global_kappa_model", "residual_model", "rows",
                         "heterogeneity", "angles"]
    assert out["rows"] == [row.to_dict()] and out["heterogeneity"]["chi2_dof"] == 1.1
    assert plain({"a": (table, [sel])}) == {"a": [out, [d]]}


def test_combined_keeps_the_rule_last_and_numpy_values_as_they_are():
    c = Combined(kappa2=np.float64(1e-4), kappa2_err=math.nan, weights=[0.5, 0.5],
                 correlation=0.1, replicates=200)
    d = c.to_dict()
    assert list(d) == ["kappa2", "kappa2_err", "weights", "correlation", "replicates", "rule"]
    assert isinstance(d["kappa2"], np.float64) and math.isnan(d["kappa2_err"])


def test_graded_block_puts_the_models_between_alpha_and_pressure_profile():
    power = GradedTest(alpha=0.5, amplitude=1.2, chi2=3.0, dof=10, chi2_dof=0.3, n_params=2,
                       statistic=4.0, p_value=0.01, preferred=True, at_search_edge=False,
                       alpha_err=0.1)
    flat = GradedTest(amplitude=1.2, chi2=3.0, dof=11, chi2_dof=0.27, n_params=1, statistic=4.0,
                      p_value=0.01, preferred=True, at_search_edge=False)
    block = GradedBlock(lam_over_mu=1.0, nu=1 / 3, rule="r", alpha=0.01,
                        fits={"graded_power": power, "graded_pressure": flat},
                        range=[7.0, 171.0])
    d = block.to_dict()
    assert list(d) == ["lam_over_mu", "nu", "rule", "alpha", "graded_power", "graded_pressure",
                       "pressure_profile", "range"]
    assert list(d["graded_power"])[0] == "alpha" and list(d["graded_power"])[-1] == "alpha_err"
    assert "alpha" not in d["graded_pressure"] and "r_p" not in d["graded_pressure"]
    noted = dataclasses.replace(block, note="graded_pressure not fitted: x").to_dict()
    assert list(noted)[-3:] == ["pressure_profile", "note", "range"]


@pytest.mark.parametrize("block", [
    FECheck(kappa2=1e-4, dofs=10, width=2.0, h=3.0, screened=0.1, elastic=None),
    Rotation(angle=0.0, mean_d_theta=0.0),
    SceneBlock(r_in=5.0, r_out=172.0, d0=None, range=[7.0, 171.0]),
])
def test_blocks_are_frozen(block):
    assert isinstance(block, Block)
    name = dataclasses.fields(block)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(block, name, 1.0)
