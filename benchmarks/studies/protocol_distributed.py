"""The distributed-source runs of the protocol study against the elastic answer to
their eigenstrain (:func:`screening.continuum.eigenstrain.distributed_source_profile`):
the report's section and its figure, functions of the run records alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks.studies.protocol_pooled import edges_of
from screening.analysis.kappa.models import Bins
from screening.continuum.eigenstrain import distributed_source_profile
from screening.continuum.resonances import resonances
from screening.continuum.theory import radial_displacement

__all__ = ["distributed_fit", "distributed_lines", "distributed_figure"]


def _amplitude_fit(y, e, shape):
    """Weighted least-squares amplitude of ``shape`` to ``y`` ± ``e``: (a, a_err, chi2/dof)."""
    w = 1.0 / e ** 2
    a = np.sum(w * y * shape) / np.sum(w * shape ** 2)
    chi2 = np.sum(w * (y - a * shape) ** 2)
    return float(a), float(1.0 / np.sqrt(np.sum(w * shape ** 2))), float(chi2 / (len(y) - 1))


def distributed_fit(rec) -> dict:
    """One run record's profile against (a) the elastic eigenstrain answer with a free
    β (its amplitude) and (b) Eq. 1 with a free amplitude; the sign of the profile."""
    p = rec["profile"]
    r, y, e = (np.asarray(p[k], float) for k in ("r", "d_r", "d_r_err"))
    ok = np.isfinite(y) & np.isfinite(e) & (e > 0)
    r, y, e = r[ok], y[ok], e[ok]
    r_in, r_out = rec["r_in"], rec["r_out"]
    # the models averaged over each bin's area, as the estimator does
    bins = Bins(edges_of(r))
    shape = bins.of(lambda x: distributed_source_profile(np.clip(x, r_in, r_out), r_in, r_out, rec["r_wall"],
                                                        beta=1.0))
    beta, beta_err, chi2_dist = _amplitude_fit(y, e, shape)
    _, _, chi2_eq1 = _amplitude_fit(y, e, bins.of(lambda x: radial_displacement(np.clip(x, r_in, r_out), r_in,
                                                                                 r_out, 1.0)))
    return {"beta": beta, "beta_err": beta_err, "chi2_dof_distributed": chi2_dist, "chi2_dof_eq1": chi2_eq1,
            "min_z": float(np.min(y / e)), "bins": int(len(y))}


def distributed_lines(recs) -> list[str]:
    """The report's section on the distributed source (empty without such runs)."""
    dist = sorted((r for r in recs if r.get("by", 0) is None and "r_wall" in r),
                  key=lambda r: (r["n"], r["pressure_target"], r["seed"]))
    if not dist:
        return []
    central = {(r["n"], r["pressure_target"], r["seed"]): r for r in recs
               if r.get("by") == 0.25 and r["protocol"] == "step-damped" and r["kn_wall_factor"] == 1}
    lines = ["## The distributed source against elasticity", "",
             "The research group's inflation script grows every disk by g(r) instead of the central disk "
             "(`growth=\"distributed\"`). Elasticity with that eigenstrain and no screening gives "
             "d_r = beta [ (1/r) int e s ds + C r + B/r ] with d_r = 0 at r_in and r_out, beta = 2K/(K + mu) "
             "<= 2 (`screening.continuum.eigenstrain`). Below: beta fitted as the only free parameter, "
             "chi2/dof of that model and of Eq. 1 (free amplitude) against the nominal bin errors, the "
             "smallest d_r / error (negative: d_r < 0 somewhere), and the estimator's verdict with kappa2 by "
             "the fit and that kappa over the annulus's first resonance kappa_1 (the paper's 0.023 is "
             "1.03 kappa_1 of its annulus), beside the central-disk inflation (25 %, step-damped) of the same "
             "packing.", "",
             "| N | P | seed | P after | beta | chi2/dof eigenstrain | chi2/dof Eq. 1 | min d_r/err | verdict "
             "| kappa2 fit | kappa / kappa_1 | central: verdict, kappa2 fit |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in dist:
        f, w = distributed_fit(r), r["row"]
        k2 = w.get("kappa2_fit")
        kr = "-" if k2 is None or k2 <= 0 else f"{np.sqrt(k2) / resonances(r['r_in'], r['r_out'], 1)[0]:.3f}"
        c = central.get((r["n"], r["pressure_target"], r["seed"]))
        cc = "-" if c is None else f"{c['row']['model']}, {c['row']['kappa2_fit']:.2g}"
        lines.append(f"| {r['n']} | {r['pressure_target']:g} | {r['seed']} | {r['pressure_after']:.3g} | "
                     f"{f['beta']:.3f} ± {f['beta_err']:.2g} | {f['chi2_dof_distributed']:.2f} | "
                     f"{f['chi2_dof_eq1']:.1f} | {f['min_z']:.1f} | {w['model']} | {_f(k2)} | {kr} | {cc} |")
    lines.append("")
    return lines


def _f(v):
    return "-" if v is None else f"{v:.3g}"


def distributed_figure(recs, path: Path) -> Path | None:
    """d_r(r) of every distributed run with its fitted eigenstrain answer."""
    dist = [r for r in recs if r.get("by", 0) is None and "r_wall" in r]
    if not dist:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = sorted({(r["n"], r["pressure_target"]) for r in dist})
    fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.4), squeeze=False)
    for ax, (n, p) in zip(axes[0], groups):
        for r in (x for x in dist if (x["n"], x["pressure_target"]) == (n, p)):
            prof = r["profile"]
            ax.errorbar(prof["r"], prof["d_r"], prof["d_r_err"], fmt=".", ms=3, label=f"seed {r['seed']}")
            rr = np.linspace(r["r_in"], r["r_out"], 200)
            beta = distributed_fit(r)["beta"]
            ax.plot(rr, distributed_source_profile(rr, r["r_in"], r["r_out"], r["r_wall"], beta=1.0) * beta,
                    "k-", lw=0.8)
        ax.axhline(0, color="0.6", lw=0.5)
        ax.set_title(f"N = {n}, P = {p:g}: distributed source", fontsize=9)
        ax.set_xlabel("r"), ax.set_ylabel("d_r")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
