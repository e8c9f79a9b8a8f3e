"""The report of the FEM benchmark (:mod:`benchmarks.perf.bench_fem`): ``fem.md`` from the
benchmark's record (``fem.json``)."""

from __future__ import annotations

__all__ = ["markdown"]


def markdown(res, repeat) -> str:
    """``fem.md`` of the benchmark record ``res`` (timings the best of ``repeat`` runs)."""
    return "\n".join(_target_lines(res, repeat) + _mesh_lines(res) + _hard_lines(res)) + "\n"


def _fmt_t(t):
    return f"{t:.3f}"


def _target_lines(res, repeat) -> list[str]:
    """The header and the targets: ``solve(tol=1e-6, model="fem2d")`` on the paper scene."""
    m = res["machine"]
    L = ["# 2D FEM and radial model: speed against error", "",
         f"Machine: {m['cpu']}, {m['cores']} cores; load average before "
         f"{[round(v, 2) for v in res['load_before']]}, after "
         f"{[round(v, 2) for v in res['load_after']]}; scikit-fem "
         f"{res['versions']['scikit-fem']}, screening {res['versions']['screening']}. "
         f"Times are the best of {repeat} runs.", "",
         "## Targets (reference scene r_in = 5, r_out = 172, d0 = 1.25)", "",
         "`solve(Scene(..., tol=1e-6), model=\"fem2d\")`; time = mesh + assembly + solve "
         "(the error check against the radial model is extra, column *check*).", "",
         "| case | order | dofs | mesh | assemble | solve | total | check | L2 error | "
         "≤ 1e-6 | ≤ 0.5 s |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in res["target"]:
        ts = t["time_s"]
        L.append(f"| {t['case']} | {t.get('element', 'P%d' % t['order'])} | {t['dofs']} | "
                 f"{_fmt_t(ts['mesh'])} | "
                 f"{_fmt_t(ts['assemble'])} | {_fmt_t(ts['solve'])} | "
                 f"{_fmt_t(t['mesh_assemble_solve_s'])} | {_fmt_t(ts['estimate'])} | "
                 f"{t['l2_rel_true']:.2e} | {'yes' if t['meets_1e-6'] else 'NO'} | "
                 f"{'yes' if t['meets_0.5s'] else 'NO'} |")
    return L


def _mesh_lines(res) -> list[str]:
    """The radial model, the Q_p and P_p sweeps, the linear solvers and the gmsh meshes."""
    L = []
    L += ["", "Radial model (`solve_radial`, tol 1e-10):", "",
          "| case | N | time [ms] | max rel. error vs closed form |", "|---|---|---|---|"]
    L += [f"| {r['case']} | {r['n']} | {r['time_s'] * 1e3:.2f} | {r['max_rel_error']:.2e} |"
          for r in res["radial"]]
    L += ["", "## Q_p on the polar quadrilaterals (what solve() uses for concentric "
          "scenes), n_θ = 8", "",
          "| case | Q | s | cells | dofs | mesh | assemble | solve | total | L2 | H1 |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["quad_sweep"]:
        L.append(f"| {r['case']} | {r['order']} | {r['step']} | {r['cells']} | {r['dofs']} | "
                 f"{_fmt_t(r['mesh'])} | {_fmt_t(r['assemble'])} | {_fmt_t(r['solve'])} | "
                 f"{_fmt_t(r['total'])} | {r['l2_rel']:.2e} | {r['h1_rel']:.2e} |")
    L += ["", "## Sweep: Lagrange triangles on the polar-mapped structured mesh "
          "(solve() with order/h given)", "",
          "| case | P | n_θ | h | dofs | mesh | assemble | solve | total | L2 | H1 | "
          "rate L2 | rate H1 |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["sweep"]:
        ts = r["time_s"]
        L.append(f"| {r['case']} | {r['order']} | {r['n_theta']} | {r['h']:.3f} | {r['dofs']} | "
                 f"{_fmt_t(ts['mesh'])} | {_fmt_t(ts['assemble'])} | {_fmt_t(ts['solve'])} | "
                 f"{_fmt_t(ts['total'])} | {r['l2_rel']:.2e} | {r['h1_rel']:.2e} | "
                 f"{r.get('rate_l2', float('nan')):.2f} | {r.get('rate_h1', float('nan')):.2f} |")
    L += ["", "![error against time](fem.png)", "",
          "## Linear solvers (P3, κ = 0.023, structured polar mesh)", "",
          "| solver | n_θ | dofs | solve [s] | L2 |", "|---|---|---|---|---|"]
    L += [f"| {r['solver']} | {r['n_theta']} | {r['dofs']} | {_fmt_t(r['solve_s'])} | "
          f"{r['l2_rel']:.2e} |" for r in res["solvers"]]
    L += ["", "## gmsh graded meshes, P3 (only boundary edges curved)", "",
          "| case | h | dofs | mesh cold | mesh cached | assemble | solve | L2 |",
          "|---|---|---|---|---|---|---|---|"]
    L += [f"| {r['case']} | {r['h']} | {r['dofs']} | {_fmt_t(r['mesh_cold_s'])} | "
          f"{_fmt_t(r['mesh_cached_s'])} | {_fmt_t(r['assemble_s'])} | {_fmt_t(r['solve_s'])} | "
          f"{r['l2_rel']:.2e} |" for r in res["gmsh"]]
    return L


def _hard_lines(res) -> list[str]:
    """The hard cases and the off-centre hole's convergence."""
    L = []
    L += ["", "## Hard cases", "",
          "`solve(scene)` (radial model) and `solve(scene, model=\"fem2d\", tol=...)`; the "
          "fem2d total covers every attempt of the check-and-refine loop and the checks.",
          "",
          "| case | radial N | radial time [s] | radial max rel. err | fem2d tol | fem2d dofs | "
          "attempts | fem2d total [s] | fem2d estimate | fem2d true L2 |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["hard"]:
        if "radial" not in r:
            continue
        f = r["fem2d"]
        if "failed" in f:
            tail = f"| {f['tol']:g} | — | — | — | failed: {f['failed']} | — |"
        else:
            tail = (f"| {f['tol']:g} | {f['dofs']} | {f['attempts']} | "
                    f"{_fmt_t(f['time_s']['total'])} | "
                    f"{f['error_estimate']:.2e} | {f['l2_rel_true']:.2e} |")
        L.append(f"| {r['case']} | {r['radial']['n']} | {r['radial']['time_s']:.4f} | "
                 f"{r['radial']['max_rel_error']:.2e} " + tail)
    hole = res["hard"][-1]
    L += ["", f"{hole['case']}: convergence to a P3 reference with h = "
          f"{hole['reference']['h']} ({hole['reference']['dofs']} dofs).", "",
          "| h | dofs | total [s] | L2 vs reference | Richardson estimate |",
          "|---|---|---|---|---|"]
    L += [f"| {lv['h']} | {lv['dofs']} | {_fmt_t(lv['time_s']['total'])} | "
          f"{lv['l2_rel_vs_reference']:.2e} | {lv['richardson_estimate']:.2e} |"
          for lv in hole["levels"]]
    a = hole["auto_tol_1e-4"]
    L += ["", f"`solve(tol=1e-4)` on it: {a['dofs']} dofs, {a['time_s']['total']:.2f} s in "
          f"all, estimate {a['error_estimate']:.2e}, L2 vs reference "
          f"{a['l2_rel_vs_reference']:.2e}."]
    return L
