"""The results of a sweep: a task's κ estimate and |d| map (``kappa.json``, ``map.npz``),
its row of the results table, and the table of a folder (``results.csv``,
``results.json``)."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from screening.provenance import versions, write_json, write_npz, write_text

__all__ = ["COLUMNS", "table_row", "analyse", "collect"]

COLUMNS = ["pressure_target", "sample", "seed", "n", "pressure", "pressure_wall", "phi", "z",
           "n_rattlers", "model", "kappa", "kappa2", "kappa_err", "kappa2_err",
           "kappa_fit", "kappa2_fit", "kappa2_fit_err", "kappa_dipole", "kappa2_dipole",
           "kappa2_dipole_err", "fit_score", "chi2_dof_elastic", "chi2_dof_elastic_compliant",
           "chi2_dof_screened", "chi2_dof_localised", "fe_residual_screened",
           "fe_residual_elastic", "alpha_graded", "alpha_graded_err",
           "chi2_dof_graded_power", "p_graded_power", "chi2_dof_graded_pressure",
           "p_graded_pressure", "r_p_two_zone", "r_p_two_zone_err", "ratio_two_zone",
           "chi2_dof_two_zone", "p_two_zone", "d0", "r_in", "r_out", "wall_time_s"]


def table_row(n, pressure, sample, seed, pack_summary, k):
    """One row of the results table (see :data:`COLUMNS`).

    Beside the verdict's four models, the elastic null models with moduli varying in r
    (:mod:`screening.analysis.kappa.graded`): the power-law exponent α of ``graded_power`` with its
    error, the core radius r_p [length] and modulus ratio of ``two_zone``, and for each
    (``graded_pressure`` too, where the run has its contact forces) χ²/dof and the p of
    its test against Eq. 1; None where not fitted."""
    fe = k.get("fe_check") or {}
    chi = k["fit"]["chi2_dof"]
    g = k.get("graded") or {}
    gp, gq, tz = (g.get(m) or {} for m in ("graded_power", "graded_pressure", "two_zone"))
    return {
        "pressure_target": pressure, "sample": sample, "seed": seed, "n": n,
        "pressure": pack_summary["pressure"], "pressure_wall": pack_summary["pressure_wall"],
        "phi": pack_summary["phi"], "z": pack_summary["z"],
        "n_rattlers": pack_summary.get("n_rattlers"),
        "model": k["model"], "kappa": k["kappa"], "kappa2": k["kappa2"],
        "kappa_err": k["kappa_err"], "kappa2_err": k["kappa2_err"],
        "kappa_fit": k["fit"]["kappa"], "kappa2_fit": k["fit"]["kappa2"],
        "kappa2_fit_err": k["fit"]["kappa2_err"],
        "kappa_dipole": k["dipole"]["kappa"], "kappa2_dipole": k["dipole"]["kappa2"],
        "kappa2_dipole_err": k["dipole"]["kappa2_err"], "fit_score": k["fit"]["score"],
        **{f"chi2_dof_{m}": chi[m] for m in chi},
        "fe_residual_screened": fe.get("screened"), "fe_residual_elastic": fe.get("elastic"),
        "alpha_graded": gp.get("alpha"), "alpha_graded_err": gp.get("alpha_err"),
        "chi2_dof_graded_power": gp.get("chi2_dof"), "p_graded_power": gp.get("p_value"),
        "chi2_dof_graded_pressure": gq.get("chi2_dof"), "p_graded_pressure": gq.get("p_value"),
        "r_p_two_zone": tz.get("r_p"), "r_p_two_zone_err": tz.get("r_p_err"),
        "ratio_two_zone": tz.get("ratio"), "chi2_dof_two_zone": tz.get("chi2_dof"),
        "p_two_zone": tz.get("p_value"),
        "d0": k["d0"], "r_in": k["r_in"], "r_out": k["r_out"],
    }


def _map(x_before, d, r_in, r_out, n=160, width=3.0):
    """|d| of the kernel-coarse-grained field on an n×n grid (NaN outside the annulus)."""
    from screening.analysis.cg_field import kernel_average

    s = np.linspace(-r_out, r_out, n)
    X, Y = np.meshgrid(s, s)
    R = np.hypot(X, Y)
    inside = (R > r_in) & (R < r_out)
    mag = np.full(X.shape, np.nan, dtype=np.float32)
    w = max(width, 2.5 * r_out / n)
    v = kernel_average(x_before, d, np.column_stack([X[inside], Y[inside]]), w, conserve=False)
    mag[inside] = np.hypot(v[:, 0], v[:, 1])
    return mag


def analyse(data, folder, bootstrap=200, fe_check=True, seed=0, extra=None):
    """κ estimate of one inflation (``data`` as from :func:`screening.analysis.kappa.read_inflation`)
    written to ``folder/kappa.json`` with the |d| map ``folder/map.npz``; returns it."""
    from screening.analysis.coarse import remove_rigid_rotation
    from screening.analysis.kappa import KappaOptions, estimate_kappa, particle_data

    folder = Path(folder)
    p = particle_data(data)
    k = estimate_kappa(p.positions, p.displacements, r_in=p.r_in, r_out=p.r_out, centre=p.centre,
                       d0=p.d0, mask=p.mask, options=KappaOptions(bootstrap=bootstrap,
                                                                  fe_check=fe_check,
                                                                  seed=seed),
                       pressure=p.pressure).to_dict()
    d, _ = remove_rigid_rotation(p.positions, p.positions + p.displacements)
    write_json(folder / "kappa.json", {**k, "versions": versions(), **(extra or {})})
    write_npz(folder / "map.npz", magnitude=_map(p.positions, d, p.r_in, p.r_out),
              r_in=p.r_in, r_out=p.r_out)
    return {**k, **(extra or {})}


def collect(out) -> dict:
    """Gather the finished tasks' rows; write ``results.csv`` and ``results.json``."""
    root = Path(out)
    rows = []
    for f in sorted((root / "tasks").glob("*/result.json")):
        rows.append(json.loads(f.read_text()))
    rows.sort(key=lambda r: (-r["pressure_target"], r["sample"]))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    write_text(root / "results.csv", buf.getvalue())
    meta = json.loads((root / "sweep.json").read_text()) if (root / "sweep.json").exists() else {}
    table = {"sweep": meta, "rows": rows, "versions": versions()}
    write_json(root / "results.json", table)
    return table
