"""Figures of the paper (matplotlib, PNG and PDF).

Each function takes plain arrays or result dicts and a path, writes the figure
atomically (temporary file, then rename) and returns the path.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["displacement_map", "save", "sector_map", "fig1_maps", "fig2_profiles", "fig3_kappa",
           "fig4_dipole", "fig5_sketch", "sweep_figures"]


#: κ measured by the paper at P = 0.394 (N = 80 000); drawn for reference in Fig. 2, 3, 5.
PAPER_KAPPA = 0.023
#: The paper's transition pressure (N = 80 000); drawn for reference in Fig. 5.
PAPER_P_C = 3.5


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path):
    """Save ``fig`` to ``path`` atomically (format from the suffix) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        # no creation date in PDFs: the same results give the same file
        meta = {"CreationDate": None} if path.suffix == ".pdf" else None
        fig.savefig(tmp, dpi=150, bbox_inches="tight", metadata=meta)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
        _pyplot().close(fig)
    return path


def displacement_map(field, r_in, r_out, path, n=400, title=None, vmax=None):
    r"""Map of :math:`|d|` of a coarse-grained field (the paper's Fig. 1).

    Parameters
    ----------
    field : callable
        ``x (2, n) -> d (2, n)``, e.g. a :class:`screening.fem.solver.Solution`.
    r_in, r_out : float
        Annulus [length]; points outside are masked.
    path : str or Path
        Output file (.png or .pdf).
    n : int
        Pixels per side.
    """
    plt = _pyplot()
    s = np.linspace(-r_out, r_out, n)
    X, Y = np.meshgrid(s, s)
    R = np.hypot(X, Y)
    inside = (R > r_in * 1.0001) & (R < r_out * 0.9999)
    mag = np.full(X.shape, np.nan)
    pts = np.vstack([X[inside], Y[inside]])
    d = np.asarray(field(pts))
    mag[inside] = np.hypot(d[0], d[1])
    fig, ax = plt.subplots(figsize=(5.2, 4.4))
    im = ax.imshow(np.ma.masked_invalid(mag), origin="lower", extent=(-r_out, r_out, -r_out, r_out),
                   cmap="viridis", vmin=0, vmax=vmax or np.nanpercentile(mag, 99))
    fig.colorbar(im, ax=ax, label="|d|")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return save(fig, path)


def sector_map(sectors: dict, path, title=None):
    """Where a κ fit sits around the annulus: one wedge per angular sector.

    ``sectors`` is the ``sectors`` block of a κ result
    (:meth:`screening.analysis.kappa.KappaResult.to_dict`): rows with ``theta_deg`` (the
    sector's angular range, degrees from +x about the centre), the signed ``kappa2``
    of the better κ family in that sector (length⁻²) and ``residual_relative`` (the
    chosen model's residual χ²/bin relative to the median sector).  Left: κ² per
    sector (colour, symmetric about 0); right: the relative residual (a sector far
    above 1 is where the model misfits).  Returns the path.
    """
    rows = sectors.get("rows") if isinstance(sectors, dict) else None
    if not rows:
        raise ValueError("sectors: need the 'sectors' block of a kappa result, with its 'rows'")
    plt = _pyplot()
    from matplotlib import colors

    lo = np.radians([r["theta_deg"][0] for r in rows])
    hi = np.radians([r["theta_deg"][1] for r in rows])
    k2 = np.array([r["kappa2"] for r in rows], float)
    res = np.array([r["residual_relative"] for r in rows], float)
    fig, ax = plt.subplots(1, 2, subplot_kw={"projection": "polar"}, figsize=(11, 5), layout="constrained")
    vmax = float(np.nanmax(np.abs(k2))) or 1.0
    cmap = plt.get_cmap("RdBu_r")
    norm = colors.Normalize(-vmax, vmax)
    ax[0].bar(0.5 * (lo + hi), np.ones_like(lo), width=hi - lo, color=cmap(norm(k2)), edgecolor="k",
              linewidth=0.5)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax[0], location="left", shrink=0.8,
                 label="sector κ²")
    ax[1].bar(0.5 * (lo + hi), res, width=hi - lo, color="0.6", edgecolor="k", linewidth=0.5)
    ax[1].plot(np.linspace(0, 2 * np.pi, 200), np.ones(200), "r--", lw=1, label="median sector")
    ax[1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    ax[0].set_title("signed κ² per sector")
    ax[1].set_title(f"{sectors.get('residual_model', 'model')} residual / median sector")
    ax[0].set_yticks([])
    if title:
        fig.suptitle(title)
    return save(fig, path)


# ----------------------------------------------------------------------------- sweep figures
def _load_task(task_folder):
    import json

    task_folder = Path(task_folder)
    k = json.loads((task_folder / "kappa.json").read_text())
    with np.load(task_folder / "map.npz") as z:
        m = {key: z[key] for key in z.files}
    return k, m


def _fitted(k):
    """The fitted κ model of a ``kappa.json`` result as a closed-form solution."""
    from screening.continuum.theory import RadialSolution

    fit = k["fit"]
    return RadialSolution(k["r_in"], k["r_out"], fit["amplitude"][fit["kappa_model"]],
                          fit["kappa2"], on_resonance="nan")


def fig1_maps(tasks, path):
    """|d| maps (coarse-grained) of the given tasks, e.g. highest and lowest pressure.

    ``tasks``: list of (label, task folder)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.6 * len(tasks), 4.0), squeeze=False)
    for ax, (label, folder) in zip(axes[0], tasks):
        k, m = _load_task(folder)
        r_out = float(m["r_out"])
        mag = m["magnitude"].astype(float)
        im = ax.imshow(np.ma.masked_invalid(mag), origin="lower", cmap="viridis",
                       extent=(-r_out, r_out, -r_out, r_out), vmin=0,
                       vmax=np.nanpercentile(mag, 99))
        fig.colorbar(im, ax=ax, label="|d|", shrink=0.85)
        ax.set_title(f"{label}: {k['model']}")
        ax.set_aspect("equal")
        ax.set_xlabel("x")
    return save(fig, path)


def fig2_profiles(tasks, path):
    """d_r(r) with error bars and the Eq. 1 / Eq. 2 (or κ² < 0) fits."""
    from screening.continuum.theory import RadialSolution

    plt = _pyplot()
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.8 * len(tasks), 3.8), squeeze=False)
    for ax, (label, folder) in zip(axes[0], tasks):
        k, _ = _load_task(folder)
        prof, fit = k["profile"], k["fit"]
        r_in, r_out = k["r_in"], k["r_out"]
        ax.errorbar(prof["r"], prof["d_r"], yerr=prof["d_r_err"], fmt="o", ms=3, color="k",
                    label="particles (binned)")
        rr = np.linspace(r_in, r_out, 400)
        amp = fit["amplitude"]
        ax.plot(rr, RadialSolution(r_in, r_out, amp["elastic"], 0.0).displacement(rr),
                label=f"Eq. 1 (χ²/dof {fit['chi2_dof']['elastic']:.3g})")
        km = fit["kappa_model"]
        name = "Eq. 2" if fit["kappa2"] > 0 else "κ² < 0"
        ax.plot(rr, _fitted(k).displacement(rr), "--",
                label=f"{name}, κ² = {fit['kappa2']:.3g} (χ²/dof {fit['chi2_dof'][km]:.3g})")
        # What the paper's κ would look like in this annulus, at the same amplitude.
        ref = RadialSolution(r_in, r_out, amp["elastic"], PAPER_KAPPA**2, on_resonance="nan")
        ax.plot(rr, ref.displacement(rr), ":", color="0.4",
                label=f"Eq. 2 with the paper's κ = {PAPER_KAPPA}")
        ax.axhline(0, color="0.7", lw=0.8)
        ax.set_xlabel("r")
        ax.set_ylabel("d_r")
        ax.set_title(f"{label}: {k['model']}")
        ax.legend(fontsize=7)
    return save(fig, path)


def fig3_kappa(rows, trans, path):
    """κ against ln(1/P): every sample, the per-pressure mean, and the P_c band (left);
    the signed κ² of both estimators with their bootstrap errors (right), which shows how
    far an elastic verdict bounds κ, beside the paper's κ = 0.023."""
    from screening.pipelines.transition import screened_kappa

    plt = _pyplot()
    p = np.array([r["pressure_target"] for r in rows])
    x = np.log(1 / p)
    y = screened_kappa(rows)
    err = np.array([r["kappa_err"] if (r.get("model") == "screened" and r.get("kappa_err"))
                    else 0.0 for r in rows])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    ax.errorbar(x, y, yerr=err, fmt="o", ms=4, color="k", alpha=0.6,
                label="samples (κ = 0 unless screened)")
    levels = np.unique(p)
    ax.plot(np.log(1 / levels), [y[p == lv].mean() for lv in levels], "s", color="C3", ms=7,
            mfc="none", label="mean per pressure")
    if trans.get("p_c"):
        lo, hi = trans["p_c_low"], trans["p_c_high"]
        for a in (ax, bx):
            a.axvspan(np.log(1 / hi), np.log(1 / lo), color="C0", alpha=0.2,
                      label=f"P_c = {trans['p_c']:.3g} [{lo:.3g}, {hi:.3g}]" if a is ax else None)
            a.axvline(np.log(1 / trans["p_c"]), color="C0")
    ax.axhline(PAPER_KAPPA, color="k", ls="--", lw=1,
               label=f"paper: κ = {PAPER_KAPPA} (N = 80 000)")
    # κ ≥ 0 by construction; keep the paper's value in view even when nothing is screened.
    ax.set_ylim(-0.002, max(1.3 * PAPER_KAPPA, 1.1 * float(np.max(y + err))))
    ax.set_xlabel("ln(1/P)")
    ax.set_ylabel("κ")
    ax.legend(fontsize=7)
    for key, dx, lab, c in (("fit", -0.04, "Eq. 2 fit", "C1"), ("dipole", 0.04, "dipole ratio", "C2")):
        v = np.array([r.get(f"kappa2_{key}", np.nan) for r in rows], float)
        e = np.array([r.get(f"kappa2_{key}_err", np.nan) for r in rows], float)
        bx.errorbar(x + dx, v, yerr=e, fmt="o", ms=4, color=c, label=f"κ² {lab} ± bootstrap")
    bx.axhline(0.0, color="0.6", lw=0.8)
    bx.axhline(PAPER_KAPPA**2, color="k", ls="--", lw=1,
               label=f"paper: κ = {PAPER_KAPPA} (N = 80 000)")
    bx.set_xlabel("ln(1/P)")
    bx.set_ylabel("κ² (signed)")
    bx.legend(fontsize=7)
    fig.tight_layout()
    return save(fig, path)


def fig4_dipole(folder, path):
    """Window-averaged dipole flux ∮∇(∇·d)·n dl against r: data and the analytic curve
    −κ² ∮d·n dl of the fitted profile."""
    plt = _pyplot()
    k, _ = _load_task(folder)
    dip, fit = k["dipole"], k["fit"]
    c = np.asarray(dip["window_centres"], float)
    half = np.asarray(dip["window_half_width"], float)
    norm = half * 32.0 / 35.0  # ∫(1 - u²)³ dr over a window
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    err = dip.get("dipole_flux_err")
    err = None if err is None else np.asarray([np.nan if e is None else e for e in err]) / norm
    ax.errorbar(c, np.asarray(dip["dipole_flux"], float) / norm, yerr=err, fmt="o", color="k",
                label="coarse-grained particles (window average, bootstrap 1σ)")
    rr = np.linspace(c.min() - half[0], c.max() + half[-1], 300)
    rr = rr[(rr >= k["r_in"]) & (rr <= k["r_out"])]
    ax.plot(rr, _fitted(k).dipole_flux(rr), label=f"analytic, fitted κ² = {fit['kappa2']:.3g}")
    ax.axhline(0, color="0.7", lw=0.8)
    ax.set_xlabel("r")
    ax.set_ylabel("∮ ∇(∇·d)·n dl")
    ax.set_title(f"P = {k['pressure_target']:g}: dipole κ² = {dip['kappa2']:.3g}")
    ax.legend(fontsize=7)
    return save(fig, path)


def fig5_sketch(rows, trans, path):
    r"""The paper's sketch: plastic-blob size ℓ ~ P^(-1/3) against the screening length
    1/κ_a; κ is observed where 1/κ_a > ℓ(P).  ℓ's prefactor is fixed by ℓ(P_c) = 1/κ_a.
    Drawn for the measured (P_c, κ_a) when the sweep has a step, and always for the
    paper's (3.5, 0.023), so a sweep without a step still shows what it is tested
    against; the predicted κ(P) (a step at P_c) is drawn beside the measured points."""
    from screening.pipelines.transition import screened_kappa

    plt = _pyplot()
    p = np.array([r["pressure_target"] for r in rows])
    y = screened_kappa(rows)
    ps = np.geomspace(min(min(p), PAPER_P_C) / 2, max(max(p), PAPER_P_C) * 2, 200)
    sketches = [(PAPER_P_C, PAPER_KAPPA, "paper (N = 80 000)", "0.5", "--")]
    if trans.get("p_c") and (trans.get("kappa_anomalous") or 0) > 0:
        sketches.insert(0, (trans["p_c"], trans["kappa_anomalous"], "this sweep", "C0", "-"))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.5, 3.6))
    for pc, ka, name, color, ls in sketches:
        a1.loglog(ps, pc ** (1 / 3) / ka * ps ** (-1 / 3), color=color, ls=ls,
                  label=f"ℓ ~ P^(-1/3), {name}")
        a1.axhline(1 / ka, color=color, ls=":", label=f"1/κ_a = {1 / ka:.3g}, {name}")
        a1.axvline(pc, color=color, ls=":", lw=0.8)
        a2.plot(np.log(1 / ps), np.where(ps < pc, ka, 0.0), color=color, ls=ls,
                label=f"predicted κ(P), {name}")
    a1.set_xlabel("P")
    a1.set_ylabel("length")
    a1.legend(fontsize=7)
    a2.plot(np.log(1 / p), y, "o", color="k", label="measured (κ = 0 unless screened)")
    a2.set_xlabel("ln(1/P)")
    a2.set_ylabel("κ")
    a2.legend(fontsize=7)
    return save(fig, path)


def sweep_figures(sweep_dir, out=None, formats=("png", "pdf")):
    """All five figures from a sweep folder's small result files; returns their paths."""
    import json

    from screening.pipelines.transition import transition

    root = Path(sweep_dir)
    table = json.loads((root / "results.json").read_text())
    rows = table["rows"]
    if not rows:
        from screening.errors import ParameterError

        raise ParameterError("DIR", f"{root} has no finished tasks")
    out = Path(out) if out else root / "figures"
    trans = transition(rows) if len({r["pressure_target"] for r in rows}) > 1 else {}
    hi = max(rows, key=lambda r: (r["pressure_target"], -r["sample"]))
    lo = min(rows, key=lambda r: (r["pressure_target"], r["sample"]))
    from screening.pipelines.sweep.task import task_dir

    picks = [(f"P = {r['pressure_target']:g}", task_dir(root, r["pressure_target"], r["sample"]))
             for r in ([hi, lo] if hi is not lo else [hi])]
    paths = []
    for fmt in formats:
        paths.append(fig1_maps(picks, out / f"fig1_maps.{fmt}"))
        paths.append(fig2_profiles(picks, out / f"fig2_profiles.{fmt}"))
        paths.append(fig3_kappa(rows, trans, out / f"fig3_kappa.{fmt}"))
        paths.append(fig4_dipole(picks[-1][1], out / f"fig4_dipole.{fmt}"))
        paths.append(fig5_sketch(rows, trans, out / f"fig5_sketch.{fmt}"))
    return paths
