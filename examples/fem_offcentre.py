"""An off-centre hole: the graded Möbius Q_p solve, checked against P3 triangles.

The issue-29 gap scene: a hole of radius 5 centred at (50, 0) inside a wall of
radius 60 (a gap of 5), displaced radially by d0 = 1, kappa = 0.05.  ``solve`` maps
the two circles onto a concentric annulus (a Möbius map, exact geometry), grades the
image grid from the map's metric and the screening length, and estimates its error
by Richardson with the order observed on its own three meshes.  The script prints
the grid, the estimate and the time, the size of the uniform image grid of the same
modelled accuracy (what the grading saves), and the relative L2 difference from an
independent solve on P3 triangles (gmsh mesh, tol 1e-5): about the triangles' own
error.  Returns (the result, that difference).

Run: ``python examples/fem_offcentre.py``.
"""

from screening.scene.eccentric import plan_eccentric
from screening.scene.observed import difference
from screening.scene.scene import Scene
from screening.scene.solve import solve


def main():
    scene = Scene(r_in=5.0, r_out=60.0, d0=1.0, kappa2=0.05**2, offset=50.0, tol=1e-6)
    res = solve(scene)
    info = res.info
    print(f"{info['element']}: {info['n_theta']} angles x {info['n_r']} layers, "
          f"{res.dofs} dofs, {len(info['attempts'])} meshes, {res.time_s['total']:.2f} s")
    print(f"error estimate {res.error_estimate:.2e} (relative L2; tol met: {res.tol_met}), "
          f"max-norm estimate {info['max_error_estimate']:.2e}, observed order "
          f"{info['observed_order']:.2f}")
    # the first mesh of each grid: the graded one and the uniform one of before
    graded, uniform = plan_eccentric(scene, 1e-6), plan_eccentric(scene, 1e-6, graded=False)
    print(f"first mesh: graded {graded.dofs()} dofs, uniform {uniform.dofs()} dofs")
    tri = solve(scene, order=3, tol=1e-5)
    diff = difference(res.field, tri.field).l2
    print(f"P3 triangles (tol 1e-5): {tri.dofs} dofs, estimate {tri.error_estimate:.2e}; "
          f"relative L2 difference from the Möbius field {diff:.2e}")
    return res, diff


if __name__ == "__main__":
    main()
