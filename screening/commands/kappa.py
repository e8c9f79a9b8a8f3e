"""``screening kappa``: elastic or dipole-screened? κ by fit and by dipoles."""

from __future__ import annotations

import sys

from ..cli import finite_float

HELP = ("kappa of an inflation run (folder or .npz): model verdict, fit and dipole "
        "estimates with bootstrap errors, FE cross-check")


def add_arguments(parser):
    parser.add_argument("path", metavar="PATH",
                        help="inflation folder, or .npz with x_before, x_after, r_in, r_out, d0")
    parser.add_argument("--method", choices=("fit", "dipole", "both"), default="both")
    parser.add_argument("--d0", choices=("fixed", "free"), default="free",
                        help="fitted amplitude: a free parameter (default) or the imposed d0")
    parser.add_argument("--bins", type=int, default=None,
                        help="bins of the fitted profile (>= 4; default: >= 1.1 wide, "
                             ">= 30 particles each, at most 30)")
    parser.add_argument("--r-min", type=finite_float, help="inner end of the analysed range "
                        "(default r_in + 2.2: the first disk layers are excluded)")
    parser.add_argument("--r-max", type=finite_float, help="outer end (default r_out - 1)")
    parser.add_argument("--bootstrap", type=int, default=200, help="bootstrap replicates")
    parser.add_argument("--seed", type=int, default=0, help="bootstrap seed")
    parser.add_argument("--no-fe", action="store_true", help="skip the FE cross-check")


def run(args) -> dict:
    from tqdm import tqdm

    from ..kappa import KappaOptions, estimate, load_inflation

    opts = KappaOptions(method=args.method, d0_mode=args.d0, bins=args.bins, r_min=args.r_min,
                        r_max=args.r_max, bootstrap=args.bootstrap, seed=args.seed,
                        fe_check=not args.no_fe)
    data = load_inflation(args.path)
    bar = tqdm(total=opts.bootstrap, desc="bootstrap", file=sys.stderr, leave=False,
               disable=opts.bootstrap == 0 or not sys.stderr.isatty())
    res = estimate(data["x_before"], data["x_after"], data["r_in"], data["r_out"], data["d0"],
                   opts, progress=lambda i, n: bar.update(1))
    bar.close()
    res["source"] = data["source"]
    res["radii_rule"] = data["radii_rule"]
    return res


def format_text(res: dict) -> str:
    def k(v):
        return "-" if v is None else f"{v:.5g}"

    fit, dip = res["fit"], res["dipole"]
    lines = [
        f"verdict: {res['model']}  (kappa = {k(res['kappa'])} ± {k(res['kappa_err'])}, "
        f"kappa^2 = {res['kappa2']:.4g} ± {res['kappa2_err']:.2g})",
        f"scene: r_in = {res['r_in']:.4g}, r_out = {res['r_out']:.4g}, d0 = {res['d0']:.4g} "
        f"({res['radii_rule']})",
        f"fit [{fit['range'][0]:.3g}, {fit['range'][1]:.3g}], {fit['bins']} bins, d0 {fit['d0']}: "
        f"kappa^2 = {fit['kappa2']:.4g} ± {fit['kappa2_err']:.2g} ({fit['kappa_model']}), "
        f"score p = {fit['score']:.3g} ({fit['test']})",
        "  chi2/dof: " + ", ".join(f"{m} {v:.3g}" for m, v in fit["chi2_dof"].items()),
        f"dipole: kappa^2 = {dip['kappa2']:.4g} ± {dip['kappa2_err']:.2g}",
    ]
    if res.get("fe_residual"):
        fe = res["fe_residual"]
        lines.append(f"FE vs coarse-grained field: screened {k(fe['screened'])}, "
                     f"elastic {k(fe['elastic'])} (relative L2)")
    for s in res["range_scan"]:
        lines.append(f"  r_min = {s['r_min']:.3g}: {s['model']} (p = {s['score']:.2g})")
    return "\n".join(lines)
