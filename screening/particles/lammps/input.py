"""LAMMPS input for the annular disk packing, rendered by pure functions.

Nothing here talks to LAMMPS: every function maps parameters to text (a data file or
a list of commands), so the input of a run can be read, diffed and tested without
running it.  :mod:`screening.particles.engine` sends it.

Geometry.  The disks are LAMMPS atoms (``atom_style sphere``, 2D).  The wall (radius
``r_out``) and the fixed central disk (radius ``r_c``) are not atoms: their Hertz forces
and energy come either from the package's native fix ``screening/annulus`` (a LAMMPS
plugin built by :mod:`screening.particles.lammps.plugin`) or from a Python ``fix external`` callback
(:class:`screening.particles.boundary.Boundary`); both carry the energy, so they work under
``minimize``, and the central disk is inflated by changing one number.

Relaxation methods (:data:`METHODS`); every one uses the same contact law:

``fire`` (default)
    FIRE minimisation (``min_style fire``, FIRE 2.0, maximum step = the tuned stable
    step scaled with the contact time at the current pressure) on the native Hertz pair
    ``screening/hertz`` and the native boundary fix.  Measured ~2x cheaper per force
    evaluation than ``fire-gran`` (``benchmarks/results/particles.md``).  Without a C++
    compiler the plugin cannot be built and the engine falls back to the styles of
    ``fire-gran`` (same forces; the result files record which engine ran).
``fire-gran``
    The same minimiser with ``gran/hertz/history`` used only as a Hertz force field
    (kt = 0, no damping, no friction) and the Python boundary callback: the default
    before the native plugin, kept as a cross-check and fallback.
``fire-lepton``
    The same minimiser on a conservative Hertz pair, ``pair_style lepton/sphere`` with
    ``E = 0.4 kn √R_eff max(0, R_i+R_j−r)^{5/2}`` and the Python boundary callback;
    slower, a cross-check that the force law is the one intended.
``md``
    Damped dynamics: velocity Verlet (``fix nve``) with ``fix viscous``, native Hertz
    pair without contact damping; time step and drag tuned (benchmark) and scaled with
    the contact time at the current pressure.
``group``
    The research group's packing dynamics: ``gran/hertz/history`` with ``γ_n = 500``,
    ``fix viscous 0.4``, time step ``1e-5``.
``group-native``
    The same packing dynamics as ``group`` (γ_n = 500, ``fix viscous 0.4``) on the
    native pair ``screening/hertz``, whose normal damping is ``gran/hertz/history``'s
    (same expression), at the time step :data:`GROUP_NATIVE_DT`.  Frictionless like
    ``group`` (kt = 0, μ = 0 there), so no tangential history is dropped: the forces are
    the same, only cheaper to evaluate.
``damped``
    The research group's inflation dynamics on the native pair: the same normal
    contact damping ``γ_n = 500`` (``pair_style screening/hertz KN 500``), ``fix viscous
    0.9``, a fixed time step :data:`DAMPED_DT` chosen by a measured dt study instead of
    their ``1e-5`` (which only costs time).  The wall and central disk carry no contact
    damping (the drag ``fix viscous`` acts on every disk; damping changes the path, not
    the mechanics of the final state).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from screening.particles.container import Container

__all__ = ["D_MEAN", "DAMPED_DT", "DEFAULT_METHOD", "GROUP_NATIVE_DT", "LARGE", "METHODS", "Method", "R_EFF_TYPICAL",
           "SMALL", "contact_time", "render_boundary", "render_data", "render_dynamics", "render_fire", "render_md",
           "render_pair", "render_r_c", "render_radii", "render_setup", "without_plugin"]

SMALL, LARGE = 1, 2  # atom types: radius 0.45 s and 0.65 s


@dataclass(frozen=True)
class Method:
    """How a packing is relaxed (the path, never the final mechanics).

    Attributes
    ----------
    name : str
        Key in :data:`METHODS`.
    integrator : {"fire", "md"}
        FIRE minimisation or damped molecular dynamics.
    pair : {"screening/hertz", "gran/hertz/history", "lepton/sphere"}
        LAMMPS pair style that evaluates the Hertz disk–disk force
        (``screening/hertz``: the native plugin, :mod:`screening.particles.lammps.plugin`).
    boundary : {"native", "callback"}
        Wall and central disk by the native fix ``screening/annulus`` or by the Python
        ``fix external`` callback.
    dt : float
        Time step in units of the contact time :func:`contact_time` at the current
        pressure when ``adaptive``; else in LAMMPS time units (mass 1, length 1, force 1).
    viscous : float
        ``fix viscous`` drag γ (force / velocity), MD only; in units of 1 / contact
        time when ``adaptive``.
    gamma_n : float
        Normal contact damping of ``gran/hertz/history`` (1 / (time·length)), MD only.
    tmax : float
        FIRE's maximum time step in units of ``dt``.  1: FIRE may shrink the step
        after an uphill move but never grow it past the stable step — with the LAMMPS
        default 10 FIRE overshoots, resets again and again, and needs ~20× more
        evaluations on these packings (measured, benchmarks/results).
    adaptive : bool
        Scale ``dt`` and ``viscous`` with the contact time at the current pressure.
    fire_modify : str
        Further ``min_modify`` keywords of FIRE (e.g. ``"alpha0 0.1"``), FIRE only.
    """

    name: str
    integrator: str
    pair: str
    boundary: str
    dt: float
    viscous: float = 0.0
    gamma_n: float = 0.0
    tmax: float = 1.0
    adaptive: bool = True
    fire_modify: str = ""


# the time step of the research group's damped inflation dynamics, in LAMMPS time units:
# the largest that the dt study accepts (benchmarks/results/damped_dt_n2000_p0.4.md;
# 2e-3 moved the profile slightly more than changing the sample does, 3e-3 is unstable)
DAMPED_DT = 1e-3

# the time step of the group's packing dynamics on the native pair (LAMMPS time units):
# N = 2000, P = 0.4, seed 6, prepare="compress": 5e-3 loses atoms in the initial
# compression (overlaps of a fresh ramp step), 3e-3 and 4e-3 come through; 3e-3 keeps a
# margin (0.21 contact times at P = 0.4; the study's "group" preparation ran at 2e-3)
GROUP_NATIVE_DT = 3e-3

# Time steps measured at the stability edge (N = 500, P ≈ 1.6, benchmarks): FIRE is
# unstable above ~0.9 t_c, MD above ~1.2 t_c; the factors keep a margin for force
# chains stiffer than the mean contact.
METHODS = {
    "fire": Method("fire", "fire", "screening/hertz", "native", dt=0.6),
    "fire-gran": Method("fire-gran", "fire", "gran/hertz/history", "callback", dt=0.6),
    "fire-lepton": Method("fire-lepton", "fire", "lepton/sphere", "callback", dt=0.6),
    "md": Method("md", "md", "screening/hertz", "native", dt=0.8, viscous=0.034),
    "group": Method("group", "md", "gran/hertz/history", "native", dt=1e-5, viscous=0.4, gamma_n=500.0,
                    adaptive=False),
    "group-native": Method("group-native", "md", "screening/hertz", "native", dt=GROUP_NATIVE_DT, viscous=0.4,
                           gamma_n=500.0, adaptive=False),
    "damped": Method("damped", "md", "screening/hertz", "native", dt=DAMPED_DT, viscous=0.9, gamma_n=500.0,
                     adaptive=False),
}


def without_plugin(method: Method) -> Method:
    """The same method on the styles that need no plugin (identical contact law)."""
    pair = "gran/hertz/history" if method.pair == "screening/hertz" else method.pair
    return dataclasses.replace(method, pair=pair, boundary="callback")

R_EFF_TYPICAL = 0.45 * 0.65 / (0.45 + 0.65)
D_MEAN = 0.45 + 0.65


def contact_time(pressure: float, kn: float) -> float:
    """Inverse vibration frequency of a typical Hertz contact at pressure P (time units).

    A typical contact carries ``f ≈ P d̄``; its overlap ``δ = (f / kn√R_eff)^{2/3}``
    and stiffness ``k = dF/dδ = 1.5 kn √R_eff δ^{1/2}``; with reduced mass 1/2,
    ``t_c = 1/√(2k)``.  Grows slowly at low pressure (``∝ P^{-1/6}``), which is what lets
    low-pressure runs take longer steps.
    """
    sq = math.sqrt(R_EFF_TYPICAL)
    delta = (pressure * D_MEAN / (kn * sq)) ** (2.0 / 3.0)
    k = 1.5 * kn * sq * math.sqrt(delta)
    return 1.0 / math.sqrt(2.0 * k)


def render_dynamics(method: Method, pressure: float, kn: float) -> list[str]:
    """Time step (and drag) for relaxing at about pressure ``pressure``."""
    tc = contact_time(pressure, kn) if method.adaptive else 1.0
    cmds = [f"timestep {method.dt * tc:.17g}"]
    if method.integrator == "md" and method.viscous > 0:
        cmds += [f"fix drag all viscous {method.viscous / tc:.17g}"]
    return cmds


DEFAULT_METHOD = "fire"


def render_data(ids, types, radius, x, box_half: float, title: str = "screening packing") -> str:
    """A LAMMPS data file (``atom_style sphere``) that LAMMPS and OVITO read.

    Parameters
    ----------
    ids, types : (N,) int arrays
        Atom ids (1-based) and types (:data:`SMALL`, :data:`LARGE`).
    radius : (N,) array
        Disk radii (length units); written as diameters, as the format requires.
    x : (N, 2) array
        Disk centres (length units).
    box_half : float
        Half-width of the square box (must exceed the wall radius).
    title : str
        First line of the file.

    Notes
    -----
    The density column is the one giving mass 1 in 3D bookkeeping
    (``1 / (4/3 π R³)``); the run resets every mass to exactly 1 after reading.
    The wall and the central disk are not atoms and do not appear in the file.
    """
    ids = np.asarray(ids)
    radius = np.asarray(radius, dtype=float)
    x = np.asarray(x, dtype=float)
    dens = 1.0 / (4.0 / 3.0 * np.pi * radius ** 3)
    head = (
        f"{title}\n\n{len(ids)} atoms\n2 atom types\n\n"
        f"{-box_half:.17g} {box_half:.17g} xlo xhi\n{-box_half:.17g} {box_half:.17g} ylo yhi\n"
        f"-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n"
    )
    rows = "\n".join(
        f"{i} {t} {2 * r:.17g} {d:.17g} {px:.17g} {py:.17g} 0"
        for i, t, r, d, px, py in zip(ids, types, radius, dens, x[:, 0], x[:, 1])
    )
    return head + rows + "\n"


def render_pair(method: Method, kn: float, r_max: float, plugin: str | None = None) -> list[str]:
    """Pair style commands for the Hertz disk–disk force ``kn √R_eff δ^{3/2}``.

    ``r_max`` is the largest disk radius (sets the cutoff ``2 r_max`` of the styles that
    need one); ``plugin`` the path of the native plugin (``screening/hertz``).
    """
    if method.pair == "screening/hertz":
        if plugin is None:
            raise ValueError("pair screening/hertz needs the native plugin "
                             "(screening.particles.lammps.plugin.plugin)")
        # the cutoff is 2 max(radius), re-taken by the plugin at every run
        damping = f" {method.gamma_n:.17g}" if method.gamma_n > 0 else ""
        return [f"plugin load {plugin}", f"pair_style screening/hertz {kn:.17g}{damping}", "pair_coeff * *"]
    if method.pair == "gran/hertz/history":
        # gran/hertz/history: F = (kn δ − m_eff γn v_n) √(δ R_eff); kt = 0, μ = 0: frictionless
        return [f"pair_style gran/hertz/history {kn:.17g} 0.0 {method.gamma_n:.17g} 0.0 0.0 0",
                "pair_coeff * *"]
    if method.pair == "lepton/sphere":
        expr = f"0.4*{kn:.17g}*sqrt(radi*radj/(radi+radj))*max(0,radi+radj-r)^2.5"
        return [f"pair_style lepton/sphere {2 * r_max:.17g}", f'pair_coeff * * "{expr}"']
    raise ValueError(f"unknown pair {method.pair!r}")


def render_boundary(method: Method, container: Container, plugin: str | None = None,
                    progress_every: int = 1000) -> list[str]:
    """The boundary fix (wall and central disk), then the progress hook.

    ``native``: ``fix boundary all screening/annulus`` (plugin), plus a ``fix external``
    whose Python callback only reports progress every ``progress_every`` steps and
    adds no force.  ``callback``: ``fix external`` computes the boundary forces in
    Python at every evaluation (:class:`screening.particles.boundary.Boundary`).
    """
    c = container
    if method.boundary == "native":
        if plugin is None:
            raise ValueError("boundary native needs the native plugin "
                             "(screening.particles.lammps.plugin.plugin)")
        load = [] if method.pair == "screening/hertz" else [f"plugin load {plugin}"]
        annulus = f"{c.r_out:.17g} {c.r_c:.17g} {c.kn:.17g} {c.kn_wall:.17g}"
        return [*load,
                f"fix boundary all screening/annulus {annulus}",
                "fix_modify boundary energy yes",
                f"fix progress all external pf/callback {int(progress_every)} {int(progress_every)}"]
    if method.boundary == "callback":
        return ["fix boundary all external pf/callback 1 1", "fix_modify boundary energy yes"]
    raise ValueError(f"unknown boundary {method.boundary!r}")


def render_r_c(method: Method, r_c: float) -> list[str]:
    """Change the central-disk radius of the native boundary fix (the callback reads
    it from Python)."""
    return [f"fix_modify boundary r_c {r_c:.17g}"] if method.boundary == "native" else []


def render_setup(data_path: str, method: Method, container: Container, r_max: float,
                 plugin: str | None = None) -> list[str]:
    """Commands that read a packing and define the force field and fixes.

    ``container`` gives the boundary and both stiffnesses; ``r_max`` is the largest disk
    radius (:func:`render_pair`), ``plugin`` the native plugin's path.

    The fix order matters: the boundary (:func:`render_boundary`), then ``fix
    store/force`` (records the pure contact force, before the viscous drag is added —
    convergence is judged on it, see docs/particles.md), then ``fix viscous``, then
    ``fix enforce2d``.
    """
    cmds = [
        "units lj",
        "dimension 2",
        "atom_style sphere",
        "atom_modify map array",
        "boundary f f p",
        "comm_modify vel yes",
        f"read_data {data_path}",
        "set group all mass 1.0",
        *render_pair(method, container.kn, r_max, plugin),
        # skin ~ 1/3 of the smallest radius: rebuilds are rare in a quasi-static packing
        "neighbor 0.15 bin",
        "neigh_modify delay 0 every 1 check yes",
        *render_boundary(method, container, plugin),
        "fix contact all store/force",
    ]
    if method.integrator == "md":
        cmds += ["fix integrate all nve"]
        if method.viscous > 0:
            cmds += ["fix drag all viscous 1.0"]  # γ is set by render_dynamics
    cmds += [
        "fix e2d all enforce2d",
        "variable fc atom sqrt(f_contact[1]^2+f_contact[2]^2)",
        "compute fcmax all reduce max v_fc",
        "variable fcmax equal c_fcmax",
        "thermo 0",
    ]
    if method.integrator == "md":
        # at rest and in balance: max |contact force| and √(kinetic energy per disk)
        # (mass 1) both below the tolerance
        cmds += ["compute kin all ke", "variable vrms equal sqrt(c_kin/atoms)",
                 "variable rest equal c_fcmax*(c_fcmax>=v_vrms)+v_vrms*(c_fcmax<v_vrms)"]
    if method.integrator == "fire":
        cmds += ["min_style fire",
                 # norm max: the largest per-atom force magnitude, i.e. max_i |F_i|
                 f"min_modify norm max tmax {method.tmax:.17g} {method.fire_modify}".rstrip()]
    return cmds


def render_radii(r_small: float, r_large: float) -> list[str]:
    """Commands setting the two disk radii; the mass is reset (``set diameter`` keeps
    the density, so it would change the mass)."""
    return [f"set type {SMALL} diameter {2 * r_small:.17g}",
            f"set type {LARGE} diameter {2 * r_large:.17g}",
            "set group all mass 1.0"]


def render_fire(force_tol: float, max_iter: int) -> list[str]:
    """One FIRE minimisation to ``max_i |F_i| < force_tol`` (or ``max_iter`` steps)."""
    return [f"minimize 0.0 {force_tol:.17g} {int(max_iter)} {int(2 * max_iter)}"]


def render_md(force_tol: float, steps: int, check_every: int = 50,
              zero_velocity: bool = False, criterion: str = "fcmax") -> list[str]:
    """Damped dynamics for up to ``steps`` steps, halting once ``criterion`` is below
    ``force_tol``: ``fcmax``, the largest *contact* force (``fix store/force``, drag
    excluded), or ``rest``, the larger of it and √(kinetic energy per disk)."""
    return [
        *(["velocity all set 0.0 0.0 0.0"] if zero_velocity else []),
        f"fix halt all halt {int(check_every)} v_{criterion} < {force_tol:.17g} error continue message no",
        f"run {int(steps)} pre yes post no",
        "unfix halt",
    ]
