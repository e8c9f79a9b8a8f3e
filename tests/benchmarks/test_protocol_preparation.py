"""The preparation section of the protocol study pairs the group's preparation with the
FIRE search of the same scene and protocol, and its Welch test is scipy's."""

import numpy as np
from scipy import stats

from benchmarks.studies.protocol_preparation import preparation_lines


def _rec(seed, phi, group, kw=1, protocol="step-damped"):
    rec = {"key": f"n2000_s{seed}" + ("_group" if group else ""), "n": 2000, "pressure_target": 0.4,
           "protocol": protocol, "by": 0.25, "kn_wall_factor": kw, "pressure_after": 60.0 + seed,
           "rattlers_after": 0.02 + 1e-3 * seed,
           "row": {"phi": phi, "z": 3.97 + 0.001 * seed, "n_rattlers": 100 + seed,
                   "kappa2_fit": 1e-3 * seed, "kappa2_dipole": 2e-3 * seed, "chi2_dof_elastic": 0.5 + 0.1 * seed}}
    if group:
        rec["prepare"] = {"prepare": "compress", "method": "group", "dt": 2e-3}
    return rec


def test_pairs_the_preparations_and_tests_them():
    grp = [0.836, 0.8355, 0.8362]
    srch = [0.832, 0.8331, 0.8309]
    recs = ([_rec(s, p, True) for s, p in enumerate(grp)] + [_rec(s, p, False) for s, p in enumerate(srch)]
            # neither a stiffer wall nor another protocol is the search's counterpart
            + [_rec(9, 0.9, False, kw=5), _rec(9, 0.9, False, protocol="step-fire")])
    lines = preparation_lines(recs)
    row = next(line for line in lines if line.startswith("| phi"))
    t, p = stats.ttest_ind(grp, srch, equal_var=False)
    assert f"{np.mean(grp):.4g} ± {np.std(grp, ddof=1):.2g} (3)" in row
    assert f"{np.mean(srch):.4g} ± {np.std(srch, ddof=1):.2g} (3)" in row
    assert row.endswith(f"| {t:.2f} | {p:.3g} |")
    assert any(line.startswith("N = 2000, P = 0.4, step-damped") for line in lines)


def test_no_section_without_both_preparations():
    assert preparation_lines([_rec(s, 0.83, False) for s in range(3)]) == []
    assert preparation_lines([_rec(0, 0.83, True), _rec(1, 0.83, False), _rec(2, 0.83, False)]) == []
