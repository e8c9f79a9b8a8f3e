"""``screening solve``: solve a scene with the model it needs (radial ODE or 2D FEM)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from screening.cli.main import finite_float
from screening.errors import ParameterError

__all__ = ["HELP", "add_arguments", "scene_from_args", "default_radii", "run", "format_text"]

HELP = ("solve a scene (annulus or off-centre hole; radial or rotational load; elastic or "
        "screened) with the radial model or 2D FEM, reporting time and error estimate")


def _int(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def add_arguments(parser):
    parser.add_argument("--r-in", type=finite_float, required=True, help="hole radius [length]")
    parser.add_argument("--r-out", type=finite_float, required=True, help="wall radius [length]")
    parser.add_argument("--d0", type=finite_float, required=True,
                        help="displacement imposed on the inner circle [length]")
    k = parser.add_mutually_exclusive_group(required=True)
    k.add_argument("--kappa", type=finite_float, help="κ_L >= 0 [1/length] (κ² = K²)")
    k.add_argument("--kappa2", type=finite_float, help="signed κ_L² [1/length²]")
    k.add_argument("--elastic", action="store_true", help="classical elasticity, κ = 0")
    parser.add_argument("--kappa-t", type=finite_float,
                        help="κ_T >= 0 [1/length]; κ_T² takes the sign of κ_L² "
                             "(default κ_T² = 3 κ_L², i.e. λ = μ)")
    parser.add_argument("--load", choices=("radial", "rotation"), default="radial",
                        help="inner datum d0 r̂ or d0 θ̂ (default radial)")
    parser.add_argument("--offset", type=finite_float, default=0.0,
                        help="x of the hole centre [length] (default 0: concentric)")
    parser.add_argument("--model", choices=("auto", "closed-form", "radial", "fem2d"),
                        default="auto",
                        help="auto: the closed form when axisymmetric, else 2D FEM; "
                             "radial: the 1D spectral model")
    parser.add_argument("--order", type=_int,
                        help="FEM triangle order 1-6 (default 3; implies fem2d)")
    parser.add_argument("--h", type=finite_float,
                        help="FEM element size at the inner circle [length] (fixes the mesh; "
                             "implies fem2d)")
    parser.add_argument("--tol", type=finite_float, default=1e-6,
                        help="relative error asked (default 1e-6)")
    parser.add_argument("--solver", choices=("auto", "pardiso", "superlu", "superlu-colamd"),
                        default="auto", help="sparse direct solver for fem2d")
    parser.add_argument("--r", type=finite_float, nargs="+", metavar="R",
                        help="radii of the angular averages (default 16 radii from the "
                             "hole edge to the wall)")
    parser.add_argument("--out", type=Path, help="folder for field.vtu and result.json")


def scene_from_args(args):
    from screening.scene.scene import Scene

    if args.elastic:
        kappa2 = 0.0
    elif args.kappa is not None:
        if args.kappa < 0:
            raise ParameterError("--kappa", f"must be >= 0, got {args.kappa!r} (use --kappa2 "
                                            "< 0 for imaginary kappa)")
        kappa2 = args.kappa**2
    else:
        kappa2 = args.kappa2
    kappa_t2 = None
    if args.kappa_t is not None:
        if args.kappa_t < 0:
            raise ParameterError("--kappa-t", f"must be >= 0, got {args.kappa_t!r}")
        if kappa2 == 0.0:
            raise ParameterError("--kappa-t", "needs a nonzero κ_L (both are Γ over a modulus)")
        kappa_t2 = math.copysign(args.kappa_t**2, kappa2)
    return Scene(args.r_in, args.r_out, args.d0, kappa2=kappa2, kappa_t2=kappa_t2,
                 load=args.load, offset=args.offset, tol=args.tol)


def default_radii(scene, n=16):
    lo = scene.r_in if scene.concentric else abs(scene.offset) + scene.r_in
    return np.geomspace(lo, scene.r_out, n)


def run(args) -> dict:
    from screening.provenance import versions, write_json
    from screening.scene.solve import solve

    scene = scene_from_args(args)
    if args.order is not None and args.order not in (1, 2, 3, 4, 5, 6):
        raise ParameterError("--order", f"must be an integer 1-6, got {args.order!r}")
    if args.h is not None and args.h <= 0:
        raise ParameterError("--h", f"must be > 0, got {args.h!r}")
    r = np.asarray(args.r, dtype=float) if args.r else default_radii(scene)
    lo = scene.r_in if scene.concentric else abs(scene.offset) + scene.r_in
    if r.min() < lo or r.max() > scene.r_out:
        raise ParameterError("--r", f"circles about the origin must lie in the domain: "
                                    f"{lo!r} <= r <= {scene.r_out!r}")
    result = solve(scene, model=args.model, order=args.order, h=args.h, solver=args.solver)
    out = result.to_dict(r=r)
    out["scene"] = {"r_in": scene.r_in, "r_out": scene.r_out, "d0": scene.d0,
                    "kappa2": scene.kappa2, "kappa_t2": scene.kappa_t2, "load": scene.load,
                    "offset": scene.offset}
    out["component"] = "d_theta" if scene.load == "rotation" else "d_r"
    out["versions"] = versions()
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        vtu = args.out / "field.vtu"
        _export(result, vtu)
        out["files"] = {"field": str(vtu), "json": str(args.out / "result.json")}
        write_json(args.out / "result.json", out)
    return out


def _export(result, path):
    """The field as .vtu: the FE field itself, or the radial profile on a polar grid."""
    if result.model == "fem2d":
        return result.field.export(path)
    import meshio

    from screening.fem.mesh import annulus

    sc = result.scene
    m = annulus(sc.r_in, sc.r_out, 2 * np.pi * sc.r_in / 128, geometry=1)
    x, y = m.p
    rr = np.clip(np.hypot(x, y), sc.r_in, sc.r_out)
    f = result.field.displacement(rr)
    if sc.load == "rotation":
        d = np.vstack([-f * y / rr, f * x / rr, 0 * f]).T
    else:
        d = np.vstack([f * x / rr, f * y / rr, 0 * f]).T
    pts = np.vstack([x, y, 0 * x]).T
    div = result.field.divergence(rr)
    meshio.Mesh(pts, [("triangle", m.t.T)], point_data={"d": d, "div_d": div}).write(path)
    return path


def format_text(result: dict) -> str:
    t = result["time_s"]
    lines = [f"model = {result['model']}, dofs = {result['dofs']}, "
             f"error estimate = {result['error_estimate']:.3g} (tol {result['tol']:.3g}, "
             f"{'met' if result['tol_met'] else 'NOT met'})",
             f"  [{result['error_kind']}]",
             "time [s]: " + ", ".join(f"{k} {v:.4f}" for k, v in t.items()),
             f"{'r':>14} {result['component']:>24}"]
    for r, d in zip(result["r"], result["d"]):
        lines.append(f"{r:14.8g} {d:24.15g}")
    if "files" in result:
        lines.append(f"wrote {result['files']['field']} and {result['files']['json']}")
    return "\n".join(lines)
