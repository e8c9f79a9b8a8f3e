/* LAMMPS command of screening: one FIRE minimisation over the disk positions and the
   logarithm of a common radius scale, to mechanical balance at a target pressure.

   screening/pfire P_T AREA FTOL PTOL MAXEVAL S0 S_MAX TMAX MU R0_1 ... R0_NTYPES [precond EVERY FLOOR SCALE]

   Disk radii are R_i = s R0_{type(i)}, u = ln s is one more degree of freedom.  Its
   generalised force is
       f_u = 2 AREA P_T - W(x, s),    W = sum over contacts of |F_c| l_c
   (the contact virial that screening/hertz and screening/annulus keep, l the centre
   distance or centre-to-contact-point distance), so at the stationary point the
   virial pressure W / (2 AREA) is exactly P_T.  (The exact gradient of
   G = U - 2 AREA P_T u differs from -f_u by sum_c |F_c| delta_c (1 + g_c / 5), g_c =
   dln R_eff/du, O(delta/sigma): its stationary point lies below P_T by that relative
   amount, 0.02-0.4 % at P = 0.4-20; see docs/particles.md.)

   The loop is LAMMPS's FIRE 2.0 (src/min_fire.cpp: semi-implicit Euler, half step
   back after an uphill step, delaystep 20, dtgrow 1.1, dtshrink 0.5, alpha0 0.25,
   alphashrink 0.99, tmin 0.02, dmax 0.1, maximum step TMAX times the current
   timestep) in the mass-weighted metric: the disks have their masses, u the mass
   MU sum_i m_i R_i^2 (the kinetic metric of a uniform breathing of all radii).
   It stops when max_i |F_i| < FTOL and |W / (2 AREA P_T) - 1| < PTOL, or after
   MAXEVAL force evaluations.  The pair cutoff is taken at S_MAX (the command sets
   the radii to S_MAX R0 for LAMMPS's init, then to s), so no contact is missed while
   s grows; when s reaches S_MAX, S_MAX grows by the same factor S_MAX / S0 and LAMMPS
   is initialised again (new cutoff, new neighbour lists), FIRE's velocities, step
   and mixing kept.

   precond EVERY FLOOR SCALE: a diagonal (Jacobi) preconditioner in FIRE's metric:
   every EVERY iterations (and after every re-initialisation) each disk's mass becomes
   SCALE k_i / c, k_i its diagonal contact stiffness floored at FLOOR times the median,
   c the largest k_i / m_i with its own mass (screening_jacobi.cpp): at SCALE 1 the
   fastest local frequency, and the stable step, stay those of the plain run.  u's mass
   follows; the own masses are put back at the end.  Serial only.

   Results (LAMMPS variables): pfire_s (final s), pfire_status (ftol | maxeval),
   pfire_iterations, pfire_regrown (how often the cutoff was re-taken).  The force evaluations are counted by the boundary fix.
   Needs pair_style screening/hertz and exactly one fix screening/annulus.
*/

#include "atom.h"
#include "comm.h"
#include "command.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "input.h"
#include "lammps.h"
#include "modify.h"
#include "neighbor.h"
#include "pair.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

using namespace LAMMPS_NS;

// the Jacobi masses of the preconditioner (screening_jacobi.cpp)
void screening_jacobi_masses(LAMMPS *lmp, Fix *boundary, const std::vector<double> &mass0, double floor_frac,
                             double mass_scale);

namespace {

class ScreeningPFire : public Command {
 public:
  explicit ScreeningPFire(LAMMPS *lmp) : Command(lmp) {}

  void command(int narg, char **arg) override
  {
    parse(narg, arg);
    update->whichflag = 1;
    update->nsteps = maxeval;
    update->firststep = update->beginstep = update->ntimestep;
    update->laststep = update->endstep = update->ntimestep + maxeval;
    // the pair cutoff follows the largest radius at init: take it at s_max
    set_radii(std::log(s_max));
    lmp->init();
    setup();
    if (every > 0) {
      save_masses();
      precondition();
    }
    const char *status = iterate();
    if (every > 0) restore_masses();
    update->whichflag = 0;
    update->firststep = update->laststep = 0;
    update->beginstep = update->endstep = 0;
    input->variable->set(fmt::format("pfire_s equal {:.17g}", std::exp(u)));
    input->variable->set(fmt::format("pfire_status string {}", status));
    input->variable->set(fmt::format("pfire_iterations equal {}", niter));
    input->variable->set(fmt::format("pfire_regrown equal {}", regrown));
  }

 private:
  double p_t = 0.0, area = 0.0, ftol = 0.0, ptol = 0.0, s_max = 0.0, tmax = 1.0, mu = 1.0;
  bigint maxeval = 0, niter = 0, regrown = 0;
  double growth = 1.0;
  std::vector<double> r0;
  double u = 0.0, vu = 0.0, fu = 0.0, mass_u = 1.0, virial = 0.0;
  Fix *boundary = nullptr;
  // the Jacobi preconditioner: refresh interval (0: off), floor, disks' own masses by tag
  bigint every = 0;
  double floor_frac = 0.1, mass_scale = 1.0;
  std::vector<double> mass0;

  void parse(int narg, char **arg)
  {
    const int ntypes = atom->ntypes;
    if (narg != 9 + ntypes && narg != 13 + ntypes)
      error->all(FLERR, "screening/pfire P_T AREA FTOL PTOL MAXEVAL S0 S_MAX TMAX MU R0_1 .. R0_{} "
                 "[precond EVERY FLOOR SCALE]", ntypes);
    if (narg == 13 + ntypes) {
      if (strcmp(arg[9 + ntypes], "precond") != 0) error->all(FLERR, "screening/pfire: unknown keyword {}", arg[9 + ntypes]);
      every = utils::bnumeric(FLERR, arg[10 + ntypes], false, lmp);
      floor_frac = utils::numeric(FLERR, arg[11 + ntypes], false, lmp);
      mass_scale = utils::numeric(FLERR, arg[12 + ntypes], false, lmp);
      if (!(every >= 1 && floor_frac > 0.0 && floor_frac <= 1.0 && mass_scale > 0.0))
        error->all(FLERR, "screening/pfire precond: need EVERY >= 1, 0 < FLOOR <= 1, SCALE > 0");
      if (comm->nprocs > 1) error->all(FLERR, "screening/pfire precond runs serially only");
    }
    p_t = utils::numeric(FLERR, arg[0], false, lmp);
    area = utils::numeric(FLERR, arg[1], false, lmp);
    ftol = utils::numeric(FLERR, arg[2], false, lmp);
    ptol = utils::numeric(FLERR, arg[3], false, lmp);
    maxeval = utils::bnumeric(FLERR, arg[4], false, lmp);
    const double s0 = utils::numeric(FLERR, arg[5], false, lmp);
    s_max = utils::numeric(FLERR, arg[6], false, lmp);
    tmax = utils::numeric(FLERR, arg[7], false, lmp);
    mu = utils::numeric(FLERR, arg[8], false, lmp);
    if (!(p_t > 0.0 && area > 0.0 && ftol > 0.0 && ptol > 0.0 && maxeval > 0 && s0 > 0.0 && s_max >= s0 &&
          tmax >= 0.02 && mu > 0.0))
      error->all(FLERR, "screening/pfire: need P_T, AREA, FTOL, PTOL, MAXEVAL, MU > 0, 0 < S0 <= S_MAX, TMAX >= 0.02");
    r0.assign(ntypes + 1, 0.0);
    for (int t = 1; t <= ntypes; t++) {
      r0[t] = utils::numeric(FLERR, arg[8 + t], false, lmp);
      if (!(r0[t] > 0.0)) error->all(FLERR, "screening/pfire: R0 of type {} must be > 0", t);
    }
    u = std::log(s0);
    growth = s_max / s0;
    if (!force->pair || strcmp(force->pair_style, "screening/hertz") != 0)
      error->all(FLERR, "screening/pfire needs pair_style screening/hertz");
    for (auto *f : modify->get_fix_list())
      if (strcmp(f->style, "screening/annulus") == 0) {
        if (boundary) error->all(FLERR, "screening/pfire: more than one fix screening/annulus");
        boundary = f;
      }
    if (!boundary) error->all(FLERR, "screening/pfire needs a fix screening/annulus");
  }

  // radii of owned and ghost disks from their type (ghost radii are not forwarded)
  void set_radii(double uu)
  {
    const double s = std::exp(uu);
    const int *type = atom->type;
    double *radius = atom->radius;
    for (int i = 0; i < atom->nlocal + atom->nghost; i++) radius[i] = s * r0[type[i]];
  }

  double contact_virial()
  {
    int dim = 0;
    const double w = *(double *) force->pair->extract("screening_virial", dim) +
        *(double *) boundary->extract("screening_virial", dim);
    double all = 0.0;
    MPI_Allreduce(&w, &all, 1, MPI_DOUBLE, MPI_SUM, world);
    return all;
  }

  void force_clear()
  {
    const int n = atom->nlocal + (force->newton ? atom->nghost : 0);
    double **f = atom->f;
    for (int i = 0; i < n; i++) f[i][0] = f[i][1] = f[i][2] = 0.0;
  }

  void forces_and_virial()
  {
    force_clear();
    if (modify->n_pre_force) modify->pre_force(0);
    force->pair->compute(0, 0);
    if (modify->n_pre_reverse) modify->pre_reverse(0, 0);
    if (force->newton) comm->reverse_comm();
    modify->post_force(0);
    virial = contact_virial();
    fu = 2.0 * area * p_t - virial;
  }

  // s reached s_max: take the cutoff at a larger s_max and start LAMMPS again
  void regrow()
  {
    s_max *= growth > 1.0 ? growth : 1.02;
    regrown++;
    set_radii(std::log(s_max));
    lmp->init();
    setup(false);
    if (every > 0) precondition();
  }

  void setup(bool at_rest = true)
  {
    update->setupflag = 1;
    atom->setup();
    modify->setup_pre_exchange();
    domain->pbc();
    domain->reset_box();
    comm->setup();
    if (neighbor->style) neighbor->setup_bins();
    comm->exchange();
    if (atom->sortfreq > 0) atom->sort();
    comm->borders();
    domain->image_check();
    domain->box_too_small_check();
    modify->setup_pre_neighbor();
    neighbor->build(1);
    modify->setup_post_neighbor();
    neighbor->ncalls = 0;
    force->setup();
    set_radii(u);
    force_clear();
    modify->setup_pre_force(0);
    force->pair->compute(0, 0);
    modify->setup_pre_reverse(0, 0);
    if (force->newton) comm->reverse_comm();
    modify->setup(0);    // the boundary fix adds its force here (one evaluation)
    virial = contact_virial();
    fu = 2.0 * area * p_t - virial;
    update->setupflag = 0;
    if (!at_rest) return;
    double **v = atom->v;
    for (int i = 0; i < atom->nlocal; i++) v[i][0] = v[i][1] = v[i][2] = 0.0;
    double m = 0.0;
    for (int i = 0; i < atom->nlocal; i++) m += atom->rmass[i] * r0[atom->type[i]] * r0[atom->type[i]];
    MPI_Allreduce(&m, &mass_u, 1, MPI_DOUBLE, MPI_SUM, world);
    mass_u *= mu * std::exp(2.0 * u);
  }

  // the disks' own masses, by tag (atoms are re-sorted during the run)
  void save_masses()
  {
    tagint top = 0;    // ids need not be contiguous
    for (int i = 0; i < atom->nlocal; i++) top = atom->tag[i] > top ? atom->tag[i] : top;
    mass0.assign(top + 1, 0.0);
    for (int i = 0; i < atom->nlocal; i++) mass0[atom->tag[i]] = atom->rmass[i];
  }

  void restore_masses()
  {
    for (int i = 0; i < atom->nlocal; i++) atom->rmass[i] = mass0[atom->tag[i]];
  }

  // masses SCALE k_i / c (see the header), in screening_jacobi.cpp; u's mass follows
  void precondition()
  {
    screening_jacobi_masses(lmp, boundary, mass0, floor_frac, mass_scale);
    double m = 0.0;
    for (int i = 0; i < atom->nlocal; i++) m += atom->rmass[i] * r0[atom->type[i]] * r0[atom->type[i]];
    mass_u = mu * m * std::exp(2.0 * u);
  }

  // Min::energy_force without the energy: re-neighbour when needed, then forces
  void energy_force()
  {
    if (neighbor->decide() == 0) {
      comm->forward_comm();
    } else {
      if (modify->n_pre_exchange) modify->pre_exchange();
      domain->pbc();
      comm->exchange();
      if (atom->sortfreq > 0 && update->ntimestep >= atom->nextsort) atom->sort();
      comm->borders();
      if (modify->n_pre_neighbor) modify->pre_neighbor();
      neighbor->build(1);
      if (modify->n_post_neighbor) modify->post_neighbor();
    }
    set_radii(u);
    forces_and_virial();
  }

  double allsum(double a)
  {
    double all = 0.0;
    MPI_Allreduce(&a, &all, 1, MPI_DOUBLE, MPI_SUM, world);
    return all;
  }

  bool converged()
  {
    double fmax2 = 0.0;
    double **f = atom->f;
    for (int i = 0; i < atom->nlocal; i++) fmax2 = std::fmax(fmax2, f[i][0] * f[i][0] + f[i][1] * f[i][1]);
    double all = 0.0;
    MPI_Allreduce(&fmax2, &all, 1, MPI_DOUBLE, MPI_MAX, world);
    return all < ftol * ftol && std::fabs(virial / (2.0 * area * p_t) - 1.0) < ptol;
  }

  double step_limit(double dt, const double *rmass)
  {
    // no disk moves further than DMAX in one step, no surface by the change of s either
    const double dmax = 0.1;
    double **v = atom->v, **f = atom->f;
    double dtv = dt, rmax = 0.0;
    for (int i = 0; i < atom->nlocal; i++) {
      const double vmax = std::fmax(std::fabs(v[i][0] + dt * f[i][0] / rmass[i]),
                                    std::fabs(v[i][1] + dt * f[i][1] / rmass[i]));
      if (dtv * vmax > dmax) dtv = dmax / vmax;
      rmax = std::fmax(rmax, r0[atom->type[i]]);
    }
    const double vs = std::fabs(vu + dt * fu / mass_u) * rmax * std::exp(u);
    if (dtv * vs > dmax) dtv = dmax / vs;
    double all = 0.0;
    MPI_Allreduce(&dtv, &all, 1, MPI_DOUBLE, MPI_MIN, world);
    return all;
  }

  const char *iterate();
};

const char *ScreeningPFire::iterate()
{
  const int delaystep = 20;
  const double dtgrow = 1.1, dtshrink = 0.5, alpha0 = 0.25, alphashrink = 0.99, tmin = 0.02;
  double dt = update->dt;
  const double dtmax = tmax * dt, dtmin = tmin * dt;
  double alpha = alpha0;
  const bigint start = update->ntimestep;
  bigint last_negative = start;
  const bigint evals0 = (bigint) boundary->compute_vector(0);
  bool stale = false;    // positions moved since the last force evaluation
  vu = 0.0;
  if (converged()) return "ftol";
  for (;;) {
    const bigint ntimestep = ++update->ntimestep;
    niter++;
    const int nlocal = atom->nlocal;
    double **v = atom->v, **f = atom->f, **x = atom->x;
    const double *rmass = atom->rmass;
    double vdotf = vu * fu / comm->nprocs;    // u is replicated on every rank
    for (int i = 0; i < nlocal; i++) vdotf += v[i][0] * f[i][0] + v[i][1] * f[i][1];
    vdotf = allsum(vdotf);
    double scale1 = 1.0, scale2 = 0.0;
    if (vdotf > 0.0) {
      double vv = mass_u * vu * vu / comm->nprocs, ff = fu * fu / mass_u / comm->nprocs;
      for (int i = 0; i < nlocal; i++) {
        vv += rmass[i] * (v[i][0] * v[i][0] + v[i][1] * v[i][1]);
        ff += (f[i][0] * f[i][0] + f[i][1] * f[i][1]) / rmass[i];
      }
      vv = allsum(vv);
      ff = allsum(ff);
      scale1 = 1.0 - alpha;
      scale2 = ff <= 1e-20 ? 0.0 : alpha * std::sqrt(vv / ff);
      if (ntimestep - last_negative > delaystep) {
        dt = std::fmin(dt * dtgrow, dtmax);
        alpha *= alphashrink;
      }
    } else {
      last_negative = ntimestep;
      if (ntimestep - start >= delaystep) {
        alpha = alpha0;
        if (dt * dtshrink >= dtmin) dt *= dtshrink;
      }
      for (int i = 0; i < nlocal; i++) {    // half step back, then stop
        x[i][0] -= 0.5 * dt * v[i][0];
        x[i][1] -= 0.5 * dt * v[i][1];
        v[i][0] = v[i][1] = v[i][2] = 0.0;
      }
      u -= 0.5 * dt * vu;
      vu = 0.0;
      stale = true;
    }
    if (stale) {
      energy_force();
      x = atom->x, v = atom->v, f = atom->f;
      stale = false;
    }
    const double dtv = step_limit(dt, rmass);
    for (int i = 0; i < atom->nlocal; i++) {
      for (int k = 0; k < 2; k++) {
        v[i][k] += dtv * f[i][k] / rmass[i];
        if (vdotf > 0.0) v[i][k] = scale1 * v[i][k] + scale2 * f[i][k] / rmass[i];
        x[i][k] += dtv * v[i][k];
      }
    }
    vu += dtv * fu / mass_u;
    if (vdotf > 0.0) vu = scale1 * vu + scale2 * fu / mass_u;
    u += dtv * vu;
    if (u > std::log(s_max)) regrow();    // setup() evaluates the forces at u
    else energy_force();
    if (every > 0 && niter % every == 0) precondition();
    if (converged()) return "ftol";
    if ((bigint) boundary->compute_vector(0) - evals0 >= maxeval) return "maxeval";
  }
}

}    // namespace

Command *screening_pfire_creator(LAMMPS *lmp)
{
  return new ScreeningPFire(lmp);
}
