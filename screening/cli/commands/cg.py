"""``screening cg``: coarse-grain an inflation run onto an FE mesh and export it."""

from __future__ import annotations

from pathlib import Path

from screening.cli.main import finite_float
from screening.errors import ParameterError

__all__ = ["HELP", "add_arguments", "run", "format_text"]

HELP = "coarse-grain particle displacements onto a curved P2 mesh; write .vtu (and a |d| map)"


def add_arguments(parser):
    parser.add_argument("path", metavar="PATH", help="inflation folder or .npz (see kappa)")
    parser.add_argument("--out", required=True, help="output .vtu or .xdmf file")
    parser.add_argument("--method", choices=("kernel", "projection"), default="kernel")
    parser.add_argument("--width", type=finite_float, default=3.0,
                        help="kernel width w [length] (kernel method)")
    parser.add_argument("--h", type=finite_float, default=4.0, help="mesh size [length] (capped to keep >= 10 edges on the inner circle)")
    parser.add_argument("--map", help="also write a PNG/PDF map of |d| (the paper's Fig. 1)")


def run(args) -> dict:
    from screening.analysis import cg_field, coarse
    from screening.analysis.kappa import read_inflation

    out = Path(args.out)
    if out.suffix not in (".vtu", ".xdmf"):
        raise ParameterError("--out", f"must end in .vtu or .xdmf, got {out.name!r}")
    if args.width <= 0:
        raise ParameterError("--width", f"must be > 0, got {args.width}")
    data = read_inflation(args.path)
    x = data.positions
    d, phi = coarse.remove_rigid_rotation(x, x + data.displacements)
    mesh = cg_field.cg_mesh(data.r_in, data.r_out, args.h)
    keep = coarse.inside_annulus(x, data.r_in, data.r_out)
    field, info = cg_field.onto_mesh(x[keep], d[keep], mesh, order=2,
                                     method=args.method, width=args.width)
    field.export(out)
    result = {"out": str(out), "rotation_removed": phi, **info.to_dict(),
              "r_in": data.r_in, "r_out": data.r_out}
    if args.map:
        from screening.pipelines.figures import displacement_map

        result["map"] = str(displacement_map(field, data.r_in, data.r_out, args.map))
    return result


def format_text(res: dict) -> str:
    extra = f", map {res['map']}" if res.get("map") else ""
    return f"wrote {res['out']} ({res['method']}, {res['dofs']} dofs){extra}"
