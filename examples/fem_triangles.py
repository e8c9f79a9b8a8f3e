"""A user's mesh file at high order: curved P2-P6 triangles with exact boundary blending.

The shipped gmsh file ``meshes/reference/hole_paper_offset40_h2.msh`` (the paper's
disk of radius 172 with a hole of radius 5 at (40, 0), straight triangles of size 2
at the hole) is loaded at geometry p = 2..6: circles are fitted to its boundaries and
every node of each boundary triangle is placed by the exact blending of the circle
into it (``screening.fem.mesh.curve``).  P_p is solved on it (elastic, the hole
displaced radially by d0 = 1) and compared with the package's own off-centre solve at
tol 1e-8 (Q8 on the Möbius grid, exact geometry): the error falls by ~10x per order.
Beside it, the same mesh with only the boundary-edge nodes on the circles (the curving of
earlier versions) stalls near 3e-5.  Returns ``{p: (blended error, edge-only error)}``.

Run: ``python examples/fem_triangles.py``.
"""

from pathlib import Path

import numpy as np

from screening.fem import mesh
from screening.fem.mesh.files import _fit_circle
from screening.fem.mesh.triangles import curve
from screening.fem.solver import solve as solve_mesh
from screening.scene.observed import difference
from screening.scene.scene import Scene
from screening.scene.solve import solve

FILE = Path(__file__).resolve().parents[1] / "meshes" / "reference" / "hole_paper_offset40_h2.msh"


def main():
    scene = Scene(r_in=5.0, r_out=172.0, d0=1.0, offset=40.0)
    ref = solve(scene, tol=1e-8)
    print(f"reference: {ref.info['element']}, {ref.dofs} dofs, estimate "
          f"{ref.error_estimate:.1e}")
    flat = mesh.load(FILE, geometry=1)
    circles = {name: _fit_circle(flat.p[:, np.unique(flat.facets[:, f])], name)
               for name, f in flat.boundaries.items()}
    out = {}
    for p in (2, 3, 4, 5, 6):
        blended = solve_mesh(mesh.load(FILE, geometry=p), p, scene.material,
                             scene.load_function())
        edges = solve_mesh(curve(flat, circles, p, curving="edges"), p, scene.material,
                           scene.load_function())
        out[p] = (difference(ref.field, blended).l2, difference(ref.field, edges).l2)
        print(f"P{p}: {blended.ndofs:6d} dofs, relative L2 error {out[p][0]:.2e} "
              f"(edge nodes only: {out[p][1]:.2e})")
    return out


if __name__ == "__main__":
    main()
