"""``screening kappa``: elastic or dipole-screened? κ by fit and by dipoles."""

from __future__ import annotations

import sys

from screening.cli.flags import as_flags
from screening.cli.main import finite_float

# the library's parameter names of the user's flags
FLAGS = {"plane": "--plane", "samples": "--pool",
         "kappa_of_interest": "--kappa-of-interest", "r_out": "--r-out",
         "r_in": "--r-in", "centre": "--centre", "centre/r_out": "--centre/--r-out"}

__all__ = ["HELP", "FLAGS", "add_arguments", "data_line", "fe_lines", "graded_lines", "headline",
           "run", "format_text"]

HELP = ("kappa of a run (inflation folder or .npz, a LAMMPS dump with compute displace/atom "
        "columns, or two dumps before/after): verdict, fit and dipole estimates with "
        "bootstrap errors, scans, FE cross-check")


def add_arguments(parser):
    parser.add_argument("path", metavar="FILE", nargs="?", default=None,
                        help="inflation folder or .npz (x_before, x_after, r_in, r_out, d0), "
                             "or a LAMMPS text dump with displace/atom columns")
    parser.add_argument("path2", metavar="FILE2", nargs="?", default=None,
                        help="a second dump (after); FILE is then the dump before, atoms "
                             "matched by id")
    parser.add_argument("--pool", metavar="RUN", nargs="+", default=None,
                        help="several samples of one scene (runs, as FILE) analysed together: "
                             "one verdict, kappa^2 with the sample-to-sample spread in its "
                             "error, each sample's values and whether they agree")
    parser.add_argument("--centre", type=finite_float, nargs=2, metavar=("X", "Y"),
                        help="centre of the scene (default: the file's, else the circle "
                             "fitted to the convex hull of the positions)")
    parser.add_argument("--r-in", type=finite_float, help="radius of the imposed "
                        "displacement (needed for dumps; default for .npz: from the file)")
    parser.add_argument("--r-out", type=finite_float, help="radius of the node d = 0 (needed "
                        "for dumps; default for .npz: from the file)")
    parser.add_argument("--method", choices=("fit", "dipole", "both"), default="both")
    parser.add_argument("--d0", choices=("fixed", "free"), default="free",
                        help="fitted amplitude: a free parameter (default) or the imposed d0 "
                             "(from the .npz)")
    parser.add_argument("--bins", type=int, default=None,
                        help="bins of the fitted profile (>= 4; default: >= one mean "
                             "neighbour spacing wide, >= 30 particles each, at most 30)")
    parser.add_argument("--r-min", type=finite_float, help="inner end of the analysed range "
                        "(default r_in + 2 mean neighbour spacings)")
    parser.add_argument("--r-max", type=finite_float, help="outer end (default r_out - one "
                                                            "spacing)")
    parser.add_argument("--bootstrap", type=int, default=200,
                        help="bootstrap replicates (>= 2/alpha = 200)")
    parser.add_argument("--seed", type=int, default=0, help="bootstrap seed")
    parser.add_argument("--no-fe", action="store_true", help="skip the FE cross-check")
    parser.add_argument("--sector-map", metavar="PNG", default=None,
                        help="also draw the per-sector kappa^2 and residual map to this file")
    parser.add_argument("--lam-over-mu", type=finite_float, default=1.0,
                        help="lambda/mu of the graded-elastic and two-zone models (> -1, "
                             "default 1); Eq. 1 does not depend on it, they do")
    parser.add_argument("--no-graded", action="store_true",
                        help="skip the graded-elastic and two-zone models")
    parser.add_argument("--kappa-of-interest", type=finite_float, default=0.023,
                        help="kappa an elastic verdict is called inconclusive about when the "
                             "run cannot detect it (default 0.023, the paper's, in the data's "
                             "length unit)")
    parser.add_argument("--plane", choices=("xy",), default=None,
                        help="project a 3D dump onto x-y (default: a dump with a z extent or "
                             "a third displacement component is refused)")
    parser.add_argument("--keep-rattlers", action="store_true",
                        help="analyse rattlers too (default: disks with fewer than 3 contacts "
                             "are excluded where the .npz has the radii and the container)")


def run(args) -> dict:
    from tqdm import tqdm

    from screening.errors import ParameterError
    from screening.analysis.kappa import KappaOptions, estimate_kappa, read

    with as_flags(FLAGS):
        opts = KappaOptions(method=args.method, d0_mode=args.d0, bins=args.bins,
                            r_min=args.r_min, r_max=args.r_max, bootstrap=args.bootstrap,
                            seed=args.seed, fe_check=not args.no_fe, graded=not args.no_graded,
                            lam_over_mu=args.lam_over_mu,
                            kappa_of_interest=args.kappa_of_interest)
        if args.pool:
            from screening.cli.commands._kappa_pool import run_pooled

            return run_pooled(args, opts)
        if args.path is None:
            raise ParameterError("FILE", "give a run (FILE), a dump pair (FILE FILE2) or "
                                         "--pool RUN RUN ...")
        data = read(args.path, args.path2, exclude_rattlers=not args.keep_rattlers,
                    centre=None if args.centre is None else tuple(args.centre),
                    r_in=args.r_in, r_out=args.r_out, plane=args.plane)
        for flag, v in (("--r-in", data.r_in), ("--r-out", data.r_out)):
            if v is None:
                raise ParameterError(flag, f"{args.path} does not say it: give {flag} R")
        bar = tqdm(total=opts.bootstrap, desc="bootstrap", file=sys.stderr, leave=False,
                   disable=not sys.stderr.isatty())
        res = estimate_kappa(data.positions, data.displacements, r_in=data.r_in,
                             r_out=data.r_out, centre=data.centre, d0=data.d0, mask=data.mask,
                             options=opts, progress=lambda i, n: bar.update(i - bar.n),
                             pressure=data.pressure).to_dict()
        bar.close()
    for w in res["warnings"]:
        sys.stderr.write(f"screening kappa: warning: {w}\n")
    res["source"] = data.source
    res["reader_notes"] = data.notes
    if args.sector_map:
        from screening.pipelines.figures import sector_map

        res["sector_map"] = str(sector_map(res["sectors"], args.sector_map, title=data.source))
    return res


def format_text(res: dict) -> str:
    if "heterogeneity" in res:  # --pool
        from screening.cli.commands._kappa_pool import format_pooled

        return format_pooled(res)

    def k(v, fmt=".5g"):
        return "-" if v is None else format(v, fmt)  # None: NaN in the JSON

    fit, dip, sc = res["fit"], res["dipole"], res["scene"]
    lines = headline(res) + [
        data_line(res),
        f"scene: centre ({sc['centre'][0]:.4g}, {sc['centre'][1]:.4g}) ({sc['centre_rule']}), "
        f"r_in = {sc['r_in']:.4g}, r_out = {sc['r_out']:.4g}, spacing s = {sc['spacing']:.3g}",
        f"particles: {res['selection']['analysed']} analysed of {res['selection']['given']} "
        f"({res['selection']['masked_out']} masked out)",
        f"fit [{fit['range'][0]:.4g}, {fit['range'][1]:.4g}], {fit['bins']} bins, d0 {fit['d0']}: "
        f"kappa^2 = {fit['kappa2']:.4g} ± {fit['kappa2_err']:.2g} ({fit['kappa_model']}), "
        f"p = {fit['p_value']:.3g}",
        "  chi2/dof: " + ", ".join(f"{m} {v:.3g}" for m, v in fit["chi2_dof"].items()),
        f"dipole: kappa^2 = {dip['kappa2']:.4g} ± {dip['kappa2_err']:.2g} ({dip['model']}, "
        f"p = {dip['p_value']:.3g})",
        f"combined: kappa^2 = {res['combined']['kappa2']:.4g} ± "
        f"{res['combined']['kappa2_err']:.2g}",
        sector_block_line(fit),
        # measured on 500 independent runs (docs/kappa.md, "Independent runs"): the
        # sectors' scatter counts displacements that cancel around the ring
        "errors: from this run's own sectors; on real packings they are 2-7x too large "
        "(measured at N = 2000-20 000, P = 0.4 and 29.35), so pool several runs (--pool)",
    ]
    lines += graded_lines(res.get("graded") or {})
    fe = res.get("fe_check")
    if fe:
        lines += fe_lines(fe)
    for s in res["range_scan"]:
        lines.append(f"  r_min = {s['r_min']:.4g}: {s['model']} (p = {s['p_value']:.2g})")
    for s in res["node_scan"]:
        lines.append(f"  r_out = {s['r_out']:.4g}: {s['model']} (p = {s['p_value']:.2g}, "
                     f"{s['kappa_model']} kappa^2 = {s['kappa2_best_family']:.4g})")
    sec = res["sectors"]
    het = sec["heterogeneity"]
    lines.append(f"angular scatter: sector profiles about the mean, chi2/bin "
                 f"{k(het['chi2_dof'], '.3g')} (1 for independent particles)")
    lines.append(f"sectors (theta range [deg]: signed kappa^2, "
                 f"{sec['residual_model']} residual chi2/bin, relative to the median):")
    for row in sec["rows"]:
        lo, hi = row["theta_deg"]
        lines.append(f"  [{lo:6.1f}, {hi:6.1f}): {k(row['kappa2'], '.3g')}, "
                     f"{k(row['residual_chi2_per_bin'], '.3g')}, "
                     f"{k(row['residual_relative'], '.2f')}")
    return "\n".join(lines)


def sector_block_line(fit: dict) -> str:
    """How the sectors were resampled: i.i.d., or in blocks of neighbours, and why."""
    b = fit.get("sector_block") or {}
    if not b:
        return "sectors: resampled one by one"
    rho = b.get("lag1_correlation")
    why = "" if rho is None else f" (neighbours' lag-1 correlation {rho:+.2f}, {b['rule']})"
    if b["block"] == 1:
        return "sectors: resampled one by one" + why
    return f"sectors: resampled in {b['blocks']} circular blocks of {b['block']}" + why


def headline(res: dict) -> list:
    """The measured kappa^2 with its error and 95 % bound, then the verdict with what the
    run resolves (no kappa the verdict forces: an elastic verdict shows none)."""
    def k(v, fmt=".3g"):
        return "-" if v is None else format(v, fmt)

    r, comb = res.get("resolution") or {}, res["combined"]
    first = f"kappa^2 = {comb['kappa2']:.3g} ± {comb['kappa2_err']:.2g} (measured: fit and dipole"\
            f" combined)"
    if r:
        first += (f"; 95 % upper bound {k(r['kappa2_upper_95'])}"
                  f" (kappa < {k(r['kappa_upper_95'])})")
    verdict = res["model"]
    if verdict == "no_fit":
        verdict = (f"no_fit: no model fits (best {res['best_model']}, goodness p = "
                   f"{res['goodness_p']:.2g} < 1e-3); see the sectors below")
    second = f"verdict: {verdict} (p = {res['p_value']:.3g})"
    if res["model"] == "screened":
        second += f", kappa = {k(res['kappa'], '.4g')} ± {k(res['kappa_err'], '.2g')}"
    if not r:
        return [first, second]
    det = ("not reached for kappa r_out in [0.05, 50]" if r["kappa_detectable"] is None else
           f"{r['kappa_detectable']:.3g} (kappa r_out = {r['kappa_r_out_detectable']:.3g})")
    if r["inconclusive"]:
        second += (f": INCONCLUSIVE for kappa = {r['kappa_of_interest']:.3g}, the run cannot "
                   f"tell it from 0")
    return [first, second, f"resolution: smallest kappa detected with {r['power']:.0%} power "
                           f"at alpha = {r['alpha']:.2g}: {det}"]


def fe_lines(fe: dict) -> list:
    """The FE cross-check and what its numbers mean."""
    def k(v):
        return "-" if v is None else format(v, ".3g")

    lines = [f"FE vs coarse-grained field (relative L2 ||d_FE - d_CG|| / ||d_CG||): screened "
             f"{k(fe['screened'])}, elastic {k(fe['elastic'])}"]
    if fe.get("expected") is not None:
        lines.append(f"  the coarse-grained noise alone leaves {k(fe['expected'])} (kernel width "
                     f"{fe['width']:.3g}): a right model sits near it, one well above it misses "
                     f"structure wider than the kernel")
    return lines


def data_line(res: dict) -> str:
    """Which data were analysed: the source with its frame and timestep where a dump."""
    n = res.get("reader_notes") or {}
    if "timestep" in n:
        where = f"frame {n['frame']} of {n['frames']} (0-based), timestep {n['timestep']}"
    elif "timesteps" in n:
        where = (f"frames {n['frames'][0]} and {n['frames'][1]}, timesteps "
                 f"{n['timesteps'][0]} -> {n['timesteps'][1]}")
    else:
        where = "positions before and after from the file"
    plane = f"; {n['plane']}" if "plane" in n else ""
    return f"data: {res.get('source', '')}: {where}{plane}"


def graded_lines(g: dict) -> list:
    """Readable lines of the graded-elastic and two-zone block (empty if not fitted)."""
    if not g:
        return []

    def f(v, fmt):
        return "-" if v is None else format(v, fmt)  # None: NaN in the JSON

    def tail(m):
        return (f"chi2/dof {f(m['chi2_dof'], '.3g')}, p vs Eq. 1 = {f(m['p_value'], '.3g')}"
                + (" (preferred)" if m["preferred"] else "")
                + (" [at search edge]" if m["at_search_edge"] else ""))

    lines = [f"elastic null models with moduli varying in r (lambda/mu = "
             f"{g['lam_over_mu']:.3g}):"]
    m = g["graded_power"]
    lines.append(f"  graded power law, moduli ~ (r/r_in)^-alpha: alpha = {f(m['alpha'], '.4g')} "
                 f"± {f(m['alpha_err'], '.2g')}, {tail(m)}")
    m = g.get("graded_pressure")
    lines.append("  graded P(r)^(1/3): " + (tail(m) if m else
                                             "- (" + g.get("note", "no contact forces in "
                                                                   "the file") + ")"))
    m = g["two_zone"]
    lines.append(f"  two-zone core: r_p = {f(m['r_p'], '.4g')} ± {f(m['r_p_err'], '.2g')}, "
                 f"modulus ratio {f(m['ratio'], '.3g')} (x/÷ {f(m['ratio_err_factor'], '.2g')}), "
                 f"{tail(m)}")
    return lines
