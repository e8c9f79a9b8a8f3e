"""Finite elements (scikit-fem) for classical and dipole-screened elasticity.

``mesh``
    Meshes of the scene domains (a package): gmsh annuli and off-centre holes,
    structured triangle and polar quadrilateral meshes, loading files, the cache.
``elements``
    Scalar elements and bases: Lagrange P1-P4 triangles, nodal Q_p quadrilaterals.
``forms``
    The classical and screened bilinear forms (scikit-fem factories) and the mass.
``assembly``
    Fast element matrices, static condensation, the system on the free dofs.
``linsolve``
    Direct solvers: PARDISO discovery (one cached record) and SuperLU.
``loads``
    Dirichlet data on the inner circle and the exact axisymmetric fields.
``solver``
    :func:`~screening.fem.solver.solve`: mesh + material + load → solution.
``solution``
    The displacement field: evaluation, fluxes, error norms.
``export``
    Writing a field for ParaView (meshio).
``locator``
    Locating points in a (curved) mesh, and probe matrices.
"""
