"""Regenerate the reference meshes in ``meshes/reference/`` (tests and benchmarks
load these files, so a user-style file path is exercised with fixed meshes).

* ``annulus_paper_h1.msh``: the paper scene's annulus (r_in = 5, r_out = 172), gmsh
  Frontal-Delaunay, inner size h = 1 graded like r (``screening.fem.mesh.annulus(...,
  generator="gmsh")``), straight-sided, gmsh 2.2 with physical lines ``inner``,
  ``outer``.
* ``hole_paper_offset40_h2.msh``: the disk r_out = 172 minus the hole r_in = 5 at
  (40, 0), h = 2 (``disk_with_hole``).
* ``annulus_unit_h0.25.msh``: the annulus 1 < r < 3, uniform h = 0.25 (the
  tests' small annulus).

(No XDMF: meshio's XDMF writer merges the line blocks and drops cell sets and field
data, so the boundary names do not survive the round trip.)

Run: ``python meshes/make_reference.py`` (a few seconds; gmsh 4.15 made the shipped
files, other gmsh versions may give other node counts).
"""

from pathlib import Path

from screening.fem.mesh.gmsh_mesh import generate

OUT = Path(__file__).parent / "reference"


def main():
    OUT.mkdir(exist_ok=True)
    for name, params in (
            ("annulus_paper_h1.msh", dict(kind="annulus", r_in=5.0, r_out=172.0, h=1.0,
                                         grading=1.0, offset=0.0, h_max=None)),
            ("hole_paper_offset40_h2.msh", dict(kind="hole", r_in=5.0, r_out=172.0,
                                               h=2.0, grading=1.0, offset=40.0,
                                               h_max=None)),
            ("annulus_unit_h0.25.msh", dict(kind="annulus", r_in=1.0, r_out=3.0,
                                           h=0.25, grading=0.0, offset=0.0,
                                           h_max=None))):
        generate(**params).write(OUT / name, file_format="gmsh22", binary=False)


if __name__ == "__main__":
    main()
