"""The preparation section of the protocol study sets the group's preparation, its faster
path and the FIRE search of the same scene and protocol side by side, and its Welch
tests are scipy's."""

import numpy as np
from scipy import stats

from benchmarks.studies.protocol_preparation import kind, preparation_lines
from screening.analysis.kappa import pool_values


def _rec(seed, phi, group, kw=1, protocol="step-damped"):
    """``group``: False (the search), "group" or "group-fast"."""
    rec = {"key": f"n2000_s{seed}" + (f"_{group}" if group else ""), "n": 2000, "pressure_target": 0.4,
           "seed": seed, "protocol": protocol, "by": 0.25, "kn_wall_factor": kw, "pressure_after": 60.0 + seed,
           "rattlers_after": 0.02 + 1e-3 * seed,
           "row": {"phi": phi, "z": 3.97 + 0.001 * seed, "n_rattlers": 100 + seed,
                   "kappa2_fit": 1e-3 * seed, "kappa2_fit_err": 1e-3, "kappa2_dipole": 2e-3 * seed,
                   "kappa2_dipole_err": 2e-3, "chi2_dof_elastic": 0.5 + 0.1 * seed, "r_p_two_zone": 20.0 + seed}}
    if group == "group":
        rec["prepare"] = {"prepare": "compress", "method": "group", "dt": 2e-3}
    elif group == "group-fast":
        rec["prepare"] = {"prepare": "compress", "method": "group-native", "tight_method": "fire"}
    return rec


def _p(a, b):
    return f"{stats.ttest_ind(a, b, equal_var=False)[1]:.3g}"


def test_sets_the_three_preparations_side_by_side_and_tests_them():
    grp = [0.836, 0.8355, 0.8362]
    fast = [0.8358, 0.8351, 0.8366, 0.8349]
    srch = [0.832, 0.8331, 0.8309]
    recs = ([_rec(s, p, "group") for s, p in enumerate(grp)] + [_rec(s, p, False) for s, p in enumerate(srch)]
            + [_rec(s, p, "group-fast") for s, p in enumerate(fast)]
            # neither a stiffer wall nor another protocol is a counterpart
            + [_rec(9, 0.9, False, kw=5), _rec(9, 0.9, "group-fast", protocol="step-fire")])
    packings = {f"pack_n2000_p0.4_s{s}{suffix}": {"force_evaluations": 1000 * (s + 1) * m, "wall_time_s": 1.0,
                                                  "loadavg": [4.0, 4.0, 4.0]}
                for s in range(4) for suffix, m in (("_group", 10), ("_group-fast", 2), ("", 1))}
    lines = preparation_lines(recs, packings)
    row = next(line for line in lines if line.startswith("| phi"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1:4] == [f"{np.mean(a):.4g} ± {np.std(a, ddof=1):.2g} ({len(a)})" for a in (grp, fast, srch)]
    assert cells[4:] == [_p(fast, grp), _p(grp, srch), _p(fast, srch)]
    cost = next(line for line in lines if line.startswith("| packing force evaluations"))
    # the group's seeds 0-2, the fast path's 0-3, the search's 0-2
    assert "| 1e+04–3e+04 (3) | 2e+03–8e+03 (4) | 1e+03–3e+03 (3) |" in cost
    assert any(line.startswith("N = 2000, P = 0.4, step-damped") for line in lines)


def test_kind_of_a_record():
    assert [kind(_rec(0, 0.83, g)) for g in (False, "group", "group-fast")] == ["search", "group", "group-fast"]


def test_no_section_without_two_preparations():
    assert preparation_lines([_rec(s, 0.83, False) for s in range(3)]) == []
    assert preparation_lines([_rec(0, 0.83, "group"), _rec(1, 0.83, False), _rec(2, 0.83, False)]) == []
    # two preparations of two seeds each suffice: the third column stays empty
    two = [_rec(s, 0.83 + 1e-3 * s, g) for s in range(2) for g in ("group", "group-fast")]
    row = next(line for line in preparation_lines(two) if line.startswith("| phi"))
    assert "| – |" in row


def test_the_search_column_takes_the_same_seeds_and_kappa2_is_pooled_per_preparation():
    fast = [_rec(s, 0.8351 + 1e-4 * s, "group-fast") for s in (4, 5, 6)]
    srch = [_rec(s, 0.8320 + 1e-4 * s, False) for s in (4, 5, 6, 7, 8)]  # seeds 7, 8: no counterpart
    lines = preparation_lines(fast + srch)
    cells = [c.strip() for c in next(ln for ln in lines if ln.startswith("| phi")).strip("|").split("|")]
    assert cells[3].endswith("(3)") and cells[3].startswith(f"{np.mean([0.8324, 0.8325, 0.8326]):.4g}")
    rp = [c.strip() for c in next(ln for ln in lines if ln.startswith("| two-zone r_p")).strip("|").split("|")]
    assert rp[2] == f"{25.0:.4g} ± {1.0:.2g} (3)"
    pooled = [c.strip() for c in next(ln for ln in lines if ln.startswith("| kappa2 fit pooled")).strip("|").split("|")]
    pv = pool_values([4e-3, 5e-3, 6e-3], [1e-3] * 3)
    assert pooled[1] == "–" and pooled[2] == pooled[3] == f"{pv.value:.3g} ± {pv.err:.2g} (Q p {pv.p_heterogeneity:.2g})"
