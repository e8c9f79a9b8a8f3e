"""``screening kappa --pool RUN RUN ...``: several samples of one scene, one verdict.

Helper of :mod:`screening.cli.commands.kappa` (not a command of its own): reads every
run as ``screening kappa RUN`` would, checks that they describe one scene (r_in, r_out
within 1 % of r_out of each other; their mean is used) and analyses them together
(:mod:`screening.analysis.kappa.pooled`).
"""

from __future__ import annotations

import numpy as np

from screening.errors import ParameterError

__all__ = ["SCENE_TOLERANCE", "runs_of", "run_pooled", "format_pooled"]

# r_in and r_out of the pooled runs may differ by this fraction of r_out (the first
# layer's radius depends on each packing's mean disk radius)
SCENE_TOLERANCE = 0.01


def runs_of(args) -> list:
    """The runs to pool: FILE (if given) then the ``--pool`` files; no FILE2."""
    if args.path2 is not None:
        raise ParameterError("--pool", "takes the runs themselves; a before/after dump pair "
                                       "cannot be pooled (give one combined dump per run)")
    runs = ([args.path] if args.path else []) + list(args.pool)
    if len(runs) < 2:
        raise ParameterError("--pool", f"needs at least 2 runs, got {len(runs)}")
    return runs


def _scene(data, runs, name):
    vals = [getattr(d, name) for d in data]
    flag = "--" + name.replace("_", "-")
    for run, v in zip(runs, vals):
        if v is None:
            raise ParameterError(flag, f"{run} does not say it: give {flag} R")
    spread = max(vals) - min(vals)
    r_out = max(d.r_out for d in data)
    if spread > SCENE_TOLERANCE * r_out:
        raise ParameterError("--pool", f"the runs are not one scene: {name} ranges over "
                                       f"{min(vals):.6g} to {max(vals):.6g} (more than "
                                       f"{SCENE_TOLERANCE:.0%} of r_out); give {flag}")
    return float(np.mean(vals))


def run_pooled(args, opts) -> dict:
    """Read the runs, pool them, return the JSON-able result with the sources."""
    from screening.analysis.kappa import Sample, Samples, estimate_kappa, read

    runs = runs_of(args)
    data = [read(run, None, exclude_rattlers=not args.keep_rattlers,
                 centre=None if args.centre is None else tuple(args.centre),
                 r_in=args.r_in, r_out=args.r_out, plane=args.plane) for run in runs]
    r_in, r_out = _scene(data, runs, "r_in"), _scene(data, runs, "r_out")
    d0s = [d.d0 for d in data if d.d0 is not None]
    samples = Samples(tuple(Sample(d.positions, d.displacements, d.mask, d.centre, str(run))
                            for d, run in zip(data, runs)),
                      d0=float(np.mean(d0s)) if d0s else None)
    pressures = [d.pressure for d in data if d.pressure is not None]
    res = estimate_kappa(samples, r_in=r_in, r_out=r_out, options=opts,
                         pressure=pressures[0] if len(pressures) == 1 == len(data) else None)
    out = res.to_dict()
    out["sources"] = [d.source for d in data]
    out["reader_notes"] = [d.notes for d in data]
    return out


def format_pooled(res: dict) -> str:
    """Readable output: the pooled κ² and its bound, the verdict, agreement, each sample."""
    def k(v, fmt=".3g"):
        return "-" if v is None else format(v, fmt)

    het, pooled = res["heterogeneity"], res["pooled"]
    n = len(res["samples"])
    lines = [f"pooled over {n} samples: kappa^2 = {k(res['kappa2'])} ± {k(res['kappa2_err'], '.2g')}"
             f" (with the sample-to-sample spread; within-sample {k(res['kappa2_err_within'], '.2g')})"
             f"; 95 % upper bound {k(res['kappa2_upper_95'])}"]
    verdict = f"verdict: {res['model']} (p = {k(res['p_value'])}"
    verdict += (f"; {k(res['p_value_within'])} with the within-sample noise only)"
                if res["null_inflation"] != 1 else ")")
    if res["model"] == "screened":
        verdict += f", kappa = {k(res['kappa'], '.4g')} ± {k(res['kappa_err'], '.2g')}"
    if res.get("inconclusive"):
        verdict += ": INCONCLUSIVE for the kappa of interest, the pool cannot tell it from 0"
    lines.append(verdict)
    r = pooled.get("resolution") or {}
    if r:
        det = "not reached" if r["kappa_detectable"] is None else f"{r['kappa_detectable']:.3g}"
        lines.append(f"resolution of the pool: smallest kappa detected with {r['power']:.0%} "
                     f"power at alpha = {r['alpha']:.2g}: {det}")
    agree = "DISAGREE" if res["heterogeneous"] else "agree"
    lines.append(f"samples {agree}: Cochran's Q = {het['q']:.3g} on {het['dof']} dof, p = "
                 f"{k(het['p_heterogeneity'])}; between-sample tau = "
                 f"{np.sqrt(het['tau2']):.3g} (I^2 = {het['i2']:.0%})")
    for s in res["samples"]:
        lines.append(f"  {s['label']}: {s['model']} (p = {k(s['p_value'])}), kappa^2 = "
                     f"{k(s['kappa2'])} ± {k(s['kappa2_err'], '.2g')} (fit {k(s['fit_kappa2'])}, "
                     f"dipole {k(s['dipole_kappa2'])}), {s['particles']} particles")
    fit = pooled["fit"]
    lines.append("pooled profile chi2/dof: " + ", ".join(f"{m} {v:.3g}" for m, v in
                                                        fit["chi2_dof"].items()))
    return "\n".join(lines)
