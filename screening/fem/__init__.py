"""Finite elements (scikit-fem) for classical and dipole-screened elasticity.

``mesh``
    Meshes of the scene domains: gmsh annuli and off-centre holes, structured and
    polar quadrilateral meshes, and their cache.
``solver``
    Elements, weak forms, assembly, the linear solve and the solution's errors.
``locator``
    Locating points in a (curved) mesh, and probe matrices.
"""
