"""Fit the a priori error model of fem2d Q_p on the polar quadrilaterals
(screening.scene.planning), for each order p:

    e ~ A_theta(p) (2 pi / n_theta)^(p+1) + A_r(p) s^(p+1)

(n_theta angles; radial cells of size s min(r, 1/kappa): geometric with log-step s
near the hole, uniform dr = s/kappa beyond r = 1/kappa, i.e. s is the radial size
in units of the local length scale of the field, the distance to the centre or the
screening length).  For each scene of a calibration family (seed 7, *not* the
benchmark's seed 15) one part is made coarse while the other is fine, and its
constant is read off the true error (closed form, degree 2p+10 rule).  Also records the ratio of
the solve's error check (``Solution.l2_error``, p+3 Gauss points per direction) to
that true error, and the time of each solve (for the choice of p).  Writes
``results/fem_calibration.json`` (every run) and ``screening/data/polar_model.json``, the
constants the library reads (:func:`screening.scene.calibration.polar_model`): the maxima
over the family (the refinement loop is the safety net), rounded to the digits in
:data:`DIGITS`.
Run: ``python -m benchmarks.calibration.calibrate_polar [--scenes 10]``, or ``--refit`` to refit the
stored rows (seconds; rewrites both files).
"""

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from benchmarks import record
from benchmarks.perf.bench_fem_family import family, scene_of
from benchmarks.record import RESULTS
from screening.fem import mesh
from screening.fem import solver as fem
from screening.fem.loads import axisymmetric_field
from screening.provenance import write_json
from screening.scene.calibration import DATA_FILE
import screening

__all__ = ["run", "main", "fit"]

# the data file of the package being calibrated (this checkout's, wherever this script is)
LIBRARY_DATA = Path(screening.__file__).resolve().parent / "data" / DATA_FILE
ORDERS = (4, 5, 6, 8, 10)
FINE = {"n_theta": 16, "step": 0.25}
LEVELS = {"n_theta": (4, 6, 8), "step": (1.6, 1.1, 0.7)}
# significant digits the library keeps of each fitted constant (the model only has to
# order the meshes; beta multiplies ln(p+1) up to ln 11, hence one digit more)
DIGITS = {"A_theta": 3, "C_r": 3, "q": 3, "a": 3, "alpha": 3, "beta": 4}


def run(s, p, n_theta, step):
    sc = scene_of(s, 1e-6)
    k = math.sqrt(abs(s["profile_kappa2"]))
    h_max = step / k if k * sc.r_out >= 0.1 else None
    t = time.perf_counter()
    m = mesh.polar_quads(sc.r_in, sc.r_out, n_theta, step, h_max)
    sol = fem.solve(m, p, sc.material, sc.load_function())
    exact = axisymmetric_field(sc.closed_form(), sc.load)[0]
    check = sol.l2_error(exact)
    dt = time.perf_counter() - t
    e = sol.errors(exact, intorder=2 * p + 10)["l2_rel"]
    return e, check, sol.ndofs, int(m.t.shape[1]), dt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=10)
    ap.add_argument("--refit", action="store_true",
                    help="refit the stored rows of results/fem_calibration.json")
    args = ap.parse_args()
    if args.refit:
        data = json.loads((RESULTS / "fem_calibration.json").read_text())
        data.pop("fit", None)
        data.update(fit(data["rows"]))
        write_json(RESULTS / "fem_calibration.json", data)
        write_json(LIBRARY_DATA, library_constants(data, "--refit"))
        return
    rows = []
    for s in family(args.scenes, 7):
        for p in ORDERS:
            for part, levels in LEVELS.items():
                for v in levels:
                    cfg = dict(FINE, **{part: v})
                    e, check, dofs, cells, dt = run(s, p, **cfg)
                    base = (2 * math.pi / v) if part == "n_theta" else v
                    rows.append({"scene": s, "order": p, "part": part, "value": v,
                                 "l2_rel": e, "check": check, "dofs": dofs,
                                 "cells": cells, "time_s": dt,
                                 "constant": e / base ** (p + 1)})
                    print(s["load"], f"{s['r_in'] / s['r_out']:.3f}",
                          f"{s['kappa_r_out']:+.2f}", p, part, v, dofs,
                          f"{e:.2e}", f"check/true {check / e:.4f}",
                          f"A = {e / base ** (p + 1):.2e}", flush=True)
    data = {"machine": record.machine(), "load": record.loadavg(), "orders": ORDERS,
            "fine": FINE, "levels": LEVELS, "rows": rows}
    data.update(fit(rows))
    write_json(RESULTS / "fem_calibration.json", data)
    write_json(LIBRARY_DATA, library_constants(data, f"--scenes {args.scenes}"))


def fit(rows, floor=1e-11):
    """The fitted constants (:func:`library_constants` rounds them): per order p, ``A_theta`` = max over the
    family of e / (2 pi/n_theta)^(p+1); the radial rate q from a least-squares fit
    of log e against log s with one intercept per scene, and ``C_r`` = max of
    e / s^q; the cost model log t = log a + alpha log cells + beta log(p+1)."""
    model = {}
    for p in ORDERS:
        # (at p = 10 only the coarsest angular level is above the rounding floor)
        ang = [r["l2_rel"] / (2 * math.pi / r["value"]) ** (p + 1) for r in rows
               if r["order"] == p and r["part"] == "n_theta" and (
                   r["l2_rel"] > floor or (r["value"] == min(LEVELS["n_theta"])
                                           and r["l2_rel"] > floor / 10))]
        rad = [r for r in rows if r["order"] == p and r["part"] == "step"
               and r["l2_rel"] > floor]
        xs, ys = [], []
        for key in {json.dumps(r["scene"], sort_keys=True) for r in rad}:
            g = [r for r in rad if json.dumps(r["scene"], sort_keys=True) == key]
            lx = np.log([r["value"] for r in g])
            ly = np.log([r["l2_rel"] for r in g])
            xs += list(lx - lx.mean())
            ys += list(ly - ly.mean())
        q = float(np.dot(xs, ys) / np.dot(xs, xs))
        c_r = max(r["l2_rel"] / r["value"] ** q for r in rad)
        model[p] = {"A_theta": max(ang), "A_theta_median": float(np.median(ang)),
                    "C_r": c_r, "q": q}
    X = np.array([[1.0, math.log(r["cells"]), math.log(r["order"] + 1)] for r in rows])
    y = np.log([r["time_s"] for r in rows])
    coef = np.linalg.lstsq(X, y, rcond=None)[0]
    cost = {"a": float(math.exp(coef[0])), "alpha": float(coef[1]), "beta": float(coef[2])}
    ratio = [r["check"] / r["l2_rel"] for r in rows if r["l2_rel"] > floor]
    out = {"model": model, "cost": cost,
           "check_over_true": {"min": min(ratio), "max": max(ratio)}}
    print(json.dumps(out, indent=1))
    return out


def _command():
    """How this script was started: ``python -m <module>`` or ``python <path>``
    (relative to the checkout)."""
    if __spec__ is not None:
        return f"python -m {__spec__.name}"
    here = Path(__file__).resolve()
    try:
        return f"python {here.relative_to(LIBRARY_DATA.parents[2])}"
    except ValueError:
        return f"python {here.name}"


def _rounded(value, key):
    return float(f"{value:.{DIGITS[key]}g}")


def library_constants(data, flags):
    """The content of ``screening/data/polar_model.json`` from a calibration ``data``
    (with its fit): the constants rounded to :data:`DIGITS`, the calibrated range of
    n_theta and s, and where they came from (``flags``: the arguments of this run)."""
    model = {str(p): v for p, v in data["model"].items()}  # int keys before a JSON trip
    return {
        "about": "a priori error and cost model of fem2d Q_p on the polar quadrilaterals "
                 "(screening.scene.planning): e ~ A_theta (2 pi/n_theta)^(p+1) + C_r s^q, "
                 "predicted seconds a cells^alpha (p+1)^beta",
        "regenerate": f"{_command()} {flags}",
        "source": "benchmarks/results/fem_calibration.json (the fit of its rows: a "
                  "calibration family of seed 7, not the benchmark's seed 15)",
        "calibration_machine": data.get("machine"),
        "digits": DIGITS,
        "orders": {str(p): {k: _rounded(model[str(p)][k], k) for k in ("A_theta", "C_r", "q")}
                   for p in ORDERS},
        "cost": {k: _rounded(v, k) for k, v in data["cost"].items()},
        "n_theta_min": min(LEVELS["n_theta"]),
        "step_max": max(LEVELS["step"]),
    }


if __name__ == "__main__":
    main()
