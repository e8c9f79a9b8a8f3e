"""NGSolve side of :mod:`benchmarks.perf.bench_fem_family` and
:mod:`benchmarks.perf.bench_fem_offcentre`: a warm worker answering JSON lines.

Runs in a separate Python that has NGSolve (NGSolve is *not* a dependency of
``screening``; install it in a throwaway venv: ``python -m venv /tmp/ngvenv &&
/tmp/ngvenv/bin/pip install ngsolve scipy``).  Each request line is one
configuration of one annulus scene::

    {"r_in": .., "r_out": .., "d0": .., "lam": .., "mu": .., "gamma": ..,
     "load": "radial"|"rotation", "order": p, "h_in": .., "maxh": .., "repeat": 1,
     "offset": 0.0, "dump": null}

and the answer line holds the wall times (mesh + curving, space + assembly, solve:
what a user waits for) and the process CPU time of them (``cpu``), the number of
free dofs and the relative L2 error against the closed form
(:mod:`screening.continuum.theory`, imported from the checkout; computed after the
timing, not counted).  Off centre (``offset``: x of the hole centre; the
load is d0 r-hat or d0 theta-hat about it) there is no closed form: with ``dump`` (a
path) the worker writes the field at the quadrature points of its own mesh
(``x``, ``y``, ``w``: points and weights of a degree 2p+4 rule on the curved cells,
``u``: the field) as ``.npz`` for the caller to compare with its reference, and
``l2_rel`` is None.  Started as ``python -m benchmarks.perf.ngsolve_worker``
with the repository root on ``PYTHONPATH`` (:func:`benchmarks.record.child_env`).

Discretisation: netgen's 2D mesher on the two circles (``maxh=h_in`` on the inner
one, ``maxh`` elsewhere, default grading 0.3), curved to the element order
(``mesh.Curve(p)``), ``VectorH1`` of order p with static condensation, the
symmetric form ``lam div u div v + 2 mu eps(u):eps(v) - gamma u.v`` and NGSolve's
sparse Cholesky (LDL^T) on the free dofs.
"""

import json
import sys
import time

import numpy as np
from netgen.geom2d import SplineGeometry
from ngsolve import (IntegrationRule, TRIG, VOL, BilinearForm, CoefficientFunction, Det,
                     GridFunction, InnerProduct, Mesh, Sym, VectorH1, div, dx, grad,
                     ngsglobals, specialcf, sqrt, x, y)

from screening.continuum.theory import RadialSolution

__all__ = ["run", "main"]

ngsglobals.msg_level = 0


def run(q):
    r_in, r_out, d0 = q["r_in"], q["r_out"], q["d0"]
    lam, mu, gamma, p = q["lam"], q["mu"], q["gamma"], q["order"]
    cx = float(q.get("offset", 0.0))
    t0, c0 = time.perf_counter(), time.process_time()
    geo = SplineGeometry()
    geo.AddCircle((0, 0), r_out, bc="outer", leftdomain=1, rightdomain=0)
    geo.AddCircle((cx, 0), r_in, bc="inner", leftdomain=0, rightdomain=1, maxh=q["h_in"])
    mesh = Mesh(geo.GenerateMesh(maxh=q["maxh"]))
    mesh.Curve(p)
    t1 = time.perf_counter()
    fes = VectorH1(mesh, order=p, dirichlet="inner|outer")
    u, v = fes.TnT()
    eps = lambda w: Sym(grad(w))  # noqa: E731
    a = BilinearForm(fes, condense=True)
    a += (lam * div(u) * div(v) + 2 * mu * InnerProduct(eps(u), eps(v))
          - gamma * InnerProduct(u, v)) * dx
    a.Assemble()
    r = sqrt((x - cx) * (x - cx) + y * y)
    if q["load"] == "rotation":
        datum = CoefficientFunction((-d0 * y / r, d0 * (x - cx) / r))
    else:
        datum = CoefficientFunction((d0 * (x - cx) / r, d0 * y / r))
    gfu = GridFunction(fes)
    gfu.Set(datum, definedon=mesh.Boundaries("inner"))
    t2 = time.perf_counter()
    # static condensation with Dirichlet data (no body force): a.mat is the Schur
    # complement on the coupling dofs; the datum lives on boundary (coupling) dofs
    res = gfu.vec.CreateVector()
    res.data = -1 * (a.mat * gfu.vec)
    inv = a.mat.Inverse(fes.FreeDofs(True), inverse="sparsecholesky")
    gfu.vec.data += inv * res
    gfu.vec.data += a.harmonic_extension * gfu.vec
    t3, c3 = time.perf_counter(), time.process_time()
    err = _l2_error(mesh, gfu, q, p) if cx == 0.0 else _dump(mesh, gfu, q, p)
    return {"mesh": t1 - t0, "assemble": t2 - t1, "solve": t3 - t2, "total": t3 - t0,
            "cpu": c3 - c0,
            "ndof": int(sum(fes.FreeDofs(True))), "ndof_all": int(fes.ndof),
            "elements": int(mesh.ne), "l2_rel": err}


def _points(mesh, gfu, p):
    """(x, y, weights, field (n, 2)) at a degree 2p+4 rule on the curved cells."""
    ir = IntegrationRule(TRIG, 2 * p + 4)
    pts = mesh.MapToAllElements(ir, VOL)
    X = np.asarray(x(pts)).ravel()
    Y = np.asarray(y(pts)).ravel()
    U = np.asarray(gfu(pts)).reshape(-1, 2)
    J = np.abs(np.asarray(Det(specialcf.JacobianMatrix(2))(pts)).ravel())
    w = np.tile(np.array([ip.weight for ip in ir]), mesh.ne) * J
    return X, Y, w, U


def _dump(mesh, gfu, q, p):
    """Write the field at the quadrature points to ``q["dump"]`` (off centre: the
    caller holds the reference); no error here."""
    if q.get("dump"):
        X, Y, w, U = _points(mesh, gfu, p)
        np.savez(q["dump"], x=X, y=Y, w=w, u=U)
    return None


def _l2_error(mesh, gfu, q, p):
    """Relative L2 error against the closed form, by a degree 2p+4 rule on the
    curved cells (the exact field is evaluated in numpy at the mapped points)."""
    X, Y, w, U = _points(mesh, gfu, p)
    k2 = q["gamma"] / (q["mu"] if q["load"] == "rotation" else q["lam"] + 2 * q["mu"])
    th = RadialSolution(q["r_in"], q["r_out"], q["d0"], k2, load=q["load"])
    rr = np.hypot(X, Y)
    f = th.displacement(np.clip(rr, q["r_in"], q["r_out"]))
    if q["load"] == "rotation":
        ex = np.vstack([-f * Y / rr, f * X / rr]).T
    else:
        ex = np.vstack([f * X / rr, f * Y / rr]).T
    e2 = np.sum(w * np.sum((U - ex) ** 2, axis=1))
    n2 = np.sum(w * np.sum(ex**2, axis=1))
    return float(np.sqrt(e2 / n2))


def main():
    for line in sys.stdin:
        q = json.loads(line)
        try:
            best = None
            for _ in range(int(q.get("repeat", 1))):
                out = run(q)
                if best is None or out["total"] < best["total"]:
                    best = out
            print(json.dumps(best), flush=True)
        except Exception as exc:  # report, keep serving
            print(json.dumps({"error": repr(exc)}), flush=True)


if __name__ == "__main__":
    main()
