/* LAMMPS plugin of screening: the frictionless Hertz disk contact and the annular
   boundary (fixed wall and fixed central disk) as native styles.

   Built on first use by screening/particles/lammps/plugin.py against the headers that the PyPI
   lammps wheel ships, and loaded with the `plugin load` command.  It exists for
   speed only: the same law runs, slower, through `gran/hertz/history` and a Python
   `fix external` callback (method "fire-gran"), and screening/particles/contacts.py checks
   every force in numpy.

   pair_style screening/hertz KN [GAMMA_N]
   pair_coeff * *
       F = KN sqrt(R_eff) delta^(3/2),  E = (2/5) KN sqrt(R_eff) delta^(5/2),
       delta = R_i + R_j - r > 0,  R_eff = R_i R_j / (R_i + R_j),
       plus, when GAMMA_N > 0 (default 0), the normal contact damping of
       gran/hertz/history:  - m_eff GAMMA_N v_n sqrt(delta R_eff),
       v_n = (v_i - v_j) . n,  m_eff = m_i m_j / (m_i + m_j) (needs comm_modify vel yes);
       the damping adds no energy (it only dissipates),
       per-atom radii (atom_style sphere).  The cutoff is 2 max(R), taken at the
       start of every run or minimisation, so `set ... diameter` between runs is safe
       (radii must not change during a run).

   fix ID group screening/annulus R_OUT R_C KN KN_WALL
       Wall (concave circle of radius R_OUT about the origin):
         delta = |x| + R - R_OUT,  R_eff = R R_OUT / (R_OUT - R),  stiffness KN_WALL;
       central disk (radius R_C at the origin):
         delta = R + R_C - |x|,  R_eff = R R_C / (R + R_C),  stiffness KN.
       Energy with fix_modify ID energy yes (so minimize sees it).
       fix_modify ID r_c VALUE changes the central-disk radius in place.
       Global vector: [0] force evaluations (calls of post_force, the same on every
       rank; no communication, so a callback on one rank may read it).

   Both styles keep the contact virial of their last evaluation, this rank's share
   (extract("screening_virial")): sum over contacts of |F| l, l the centre distance
   (pair) or the distance from the disk centre to the contact point on the circle
   (fix), so that P = (sum over ranks) / (2 A).  The pressure-controlled FIRE command
   screening/pfire (screening_pfire.cpp) reads it.
*/

#include "atom.h"
#include "command.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
// the layout of lammpsplugin_t in LAMMPS's lammpsplugin.h, which the wheel does not ship
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
}

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

class PairScreeningHertz : public Pair {
 public:
  explicit PairScreeningHertz(LAMMPS *lmp) : Pair(lmp), kn(0.0), gamma_n(0.0), cut(0.0)
  {
    single_enable = 0;
    restartinfo = 0;
    writedata = 0;
  }

  ~PairScreeningHertz() override
  {
    if (allocated) {
      memory->destroy(setflag);
      memory->destroy(cutsq);
    }
  }

  void compute(int eflag, int vflag) override
  {
    ev_init(eflag, vflag);
    double **x = atom->x;
    double **f = atom->f;
    const double *radius = atom->radius;
    const int nlocal = atom->nlocal;
    const int newton_pair = force->newton_pair;
    const int inum = list->inum;
    const int *ilist = list->ilist;
    const int *numneigh = list->numneigh;
    int **firstneigh = list->firstneigh;
    double **v = atom->v;
    const double *rmass = atom->rmass;
    const bool damped = gamma_n > 0.0;
    double evdwl = 0.0;
    virial_sum = 0.0;

    for (int ii = 0; ii < inum; ii++) {
      const int i = ilist[ii];
      const double xi = x[i][0], yi = x[i][1], zi = x[i][2], radi = radius[i];
      const int *jlist = firstneigh[i];
      const int jnum = numneigh[i];
      double fxi = 0.0, fyi = 0.0, fzi = 0.0;
      for (int jj = 0; jj < jnum; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        const double delx = xi - x[j][0], dely = yi - x[j][1], delz = zi - x[j][2];
        const double rsq = delx * delx + dely * dely + delz * delz;
        const double radsum = radi + radius[j];
        if (rsq >= radsum * radsum) continue;
        if (rsq == 0.0) error->one(FLERR, "screening/hertz: two disks at the same position");
        const double r = std::sqrt(rsq);
        const double delta = radsum - r;
        const double poly = std::sqrt(radi * radius[j] / radsum * delta);
        const double fmag = kn * poly * delta;
        double fpair = fmag / r;
        if (damped) {
          // gran/hertz/history's normal damping, same expression and sign
          const double vnnr = (v[i][0] - v[j][0]) * delx + (v[i][1] - v[j][1]) * dely +
              (v[i][2] - v[j][2]) * delz;
          const double meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
          fpair -= meff * gamma_n * vnnr / rsq * poly;
        }
        // a pair with a ghost is computed on both of its ranks without newton_pair
        virial_sum += (newton_pair || j < nlocal) ? fmag * r : 0.5 * fmag * r;
        fxi += delx * fpair;
        fyi += dely * fpair;
        fzi += delz * fpair;
        if (newton_pair || j < nlocal) {
          f[j][0] -= delx * fpair;
          f[j][1] -= dely * fpair;
          f[j][2] -= delz * fpair;
        }
        if (evflag) {
          if (eflag) evdwl = 0.4 * fmag * delta;
          ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair, delx, dely, delz);
        }
      }
      f[i][0] += fxi;
      f[i][1] += fyi;
      f[i][2] += fzi;
    }
    if (vflag_fdotr) virial_fdotr_compute();
  }

  void settings(int narg, char **arg) override
  {
    if (narg != 1 && narg != 2) error->all(FLERR, "Illegal pair_style screening/hertz command: KN [GAMMA_N]");
    kn = utils::numeric(FLERR, arg[0], false, lmp);
    if (kn <= 0.0) error->all(FLERR, "pair_style screening/hertz: KN must be > 0");
    gamma_n = narg == 2 ? utils::numeric(FLERR, arg[1], false, lmp) : 0.0;
    if (gamma_n < 0.0) error->all(FLERR, "pair_style screening/hertz: GAMMA_N must be >= 0");
  }

  void coeff(int narg, char **arg) override
  {
    if (narg != 2) error->all(FLERR, "Incorrect args for pair_coeff screening/hertz: * *");
    if (!allocated) allocate();
    int ilo, ihi, jlo, jhi;
    utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
    utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
    for (int i = ilo; i <= ihi; i++)
      for (int j = (jlo > i ? jlo : i); j <= jhi; j++) setflag[i][j] = 1;
  }

  void init_style() override
  {
    if (!atom->radius_flag || !atom->rmass_flag)
      error->all(FLERR, "pair screening/hertz requires atom_style sphere");
    if (gamma_n > 0.0 && !comm->ghost_velocity)
      error->all(FLERR, "pair screening/hertz with GAMMA_N > 0 requires comm_modify vel yes");
    neighbor->add_request(this);
    double rmax = 0.0, all = 0.0;
    for (int i = 0; i < atom->nlocal; i++) rmax = radius_max(rmax, atom->radius[i]);
    MPI_Allreduce(&rmax, &all, 1, MPI_DOUBLE, MPI_MAX, world);
    if (all <= 0.0) error->all(FLERR, "pair screening/hertz: no disk with a positive radius");
    cut = 2.0 * all;
  }

  double init_one(int, int) override { return cut; }

  void *extract(const char *name, int &dim) override
  {
    dim = 0;
    if (strcmp(name, "screening_virial") == 0) return (void *) &virial_sum;
    return nullptr;
  }

 private:
  double kn, gamma_n, cut;
  double virial_sum = 0.0;

  static double radius_max(double a, double b) { return a > b ? a : b; }

  void allocate()
  {
    allocated = 1;
    const int n = atom->ntypes + 1;
    memory->create(setflag, n, n, "pair:setflag");
    for (int i = 1; i < n; i++)
      for (int j = i; j < n; j++) setflag[i][j] = 0;
    memory->create(cutsq, n, n, "pair:cutsq");
  }
};

class FixScreeningAnnulus : public Fix {
 public:
  FixScreeningAnnulus(LAMMPS *lmp, int narg, char **arg) :
      Fix(lmp, narg, arg), ncalls(0), energy(0.0)
  {
    if (narg != 7) error->all(FLERR, "Illegal fix screening/annulus command: R_OUT R_C KN KN_WALL");
    r_out = utils::numeric(FLERR, arg[3], false, lmp);
    r_c = utils::numeric(FLERR, arg[4], false, lmp);
    kn = utils::numeric(FLERR, arg[5], false, lmp);
    kn_wall = utils::numeric(FLERR, arg[6], false, lmp);
    if (!(r_c > 0.0 && r_c < r_out && kn > 0.0 && kn_wall > 0.0))
      error->all(FLERR, "fix screening/annulus: need 0 < R_C < R_OUT, KN > 0, KN_WALL > 0");
    if (!atom->radius_flag) error->all(FLERR, "fix screening/annulus requires atom_style sphere");
    scalar_flag = 1;
    vector_flag = 1;
    size_vector = 1;
    global_freq = 1;
    extscalar = 1;
    extvector = 0;
    energy_global_flag = 1;
    dynamic_group_allow = 1;
  }

  int setmask() override { return POST_FORCE | MIN_POST_FORCE; }
  void setup(int vflag) override { post_force(vflag); }
  void min_setup(int vflag) override { post_force(vflag); }
  void min_post_force(int vflag) override { post_force(vflag); }

  void post_force(int) override
  {
    ncalls++;
    double **x = atom->x;
    double **f = atom->f;
    const double *radius = atom->radius;
    const int *mask = atom->mask;
    const int nlocal = atom->nlocal;
    double e = 0.0, w = 0.0;
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double rad = radius[i];
      const double rho = std::sqrt(x[i][0] * x[i][0] + x[i][1] * x[i][1]);
      const double dw = rho + rad - r_out;
      if (dw > 0.0) {
        const double fm = kn_wall * std::sqrt(rad * r_out / (r_out - rad) * dw) * dw;
        f[i][0] -= fm * x[i][0] / rho;
        f[i][1] -= fm * x[i][1] / rho;
        e += 0.4 * fm * dw;
        w += fm * (r_out - rho);
      }
      const double dc = rad + r_c - rho;
      if (dc > 0.0) {
        if (rho == 0.0) error->one(FLERR, "fix screening/annulus: a disk at the centre");
        const double fm = kn * std::sqrt(rad * r_c / (rad + r_c) * dc) * dc;
        f[i][0] += fm * x[i][0] / rho;
        f[i][1] += fm * x[i][1] / rho;
        e += 0.4 * fm * dc;
        w += fm * (rho - r_c);
      }
    }
    energy = e;
    virial_sum = w;
  }

  double compute_scalar() override
  {
    double all = 0.0;
    MPI_Allreduce(&energy, &all, 1, MPI_DOUBLE, MPI_SUM, world);
    return all;
  }

  double compute_vector(int) override { return static_cast<double>(ncalls); }

  void *extract(const char *name, int &dim) override
  {
    dim = 0;
    if (strcmp(name, "screening_virial") == 0) return (void *) &virial_sum;
    return nullptr;
  }

  int modify_param(int narg, char **arg) override
  {
    if (strcmp(arg[0], "r_c") == 0) {
      if (narg < 2) error->all(FLERR, "fix_modify screening/annulus r_c VALUE");
      const double v = utils::numeric(FLERR, arg[1], false, lmp);
      if (!(v > 0.0 && v < r_out)) error->all(FLERR, "fix_modify screening/annulus: need 0 < r_c < r_out");
      r_c = v;
      return 2;
    }
    return 0;
  }

 private:
  double r_out, r_c, kn, kn_wall;
  bigint ncalls;
  double energy;
  double virial_sum = 0.0;
};

Pair *pair_creator(LAMMPS *lmp)
{
  return new PairScreeningHertz(lmp);
}

Fix *fix_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixScreeningAnnulus(lmp, narg, arg);
}

}    // namespace

// screening/pfire, in screening_pfire.cpp (compiled into the same library)
Command *screening_pfire_creator(LAMMPS *lmp);

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;
  plugin.version = SCREENING_LAMMPS_VERSION;
  plugin.style = "pair";
  plugin.name = "screening/hertz";
  plugin.info = "screening: frictionless Hertz disks";
  plugin.author = "screening developers";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_creator;
  plugin.handle = handle;
  (*reg)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "screening/annulus";
  plugin.info = "screening: Hertz wall and central disk of the annulus";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_creator;
  (*reg)(&plugin, lmp);

  plugin.style = "command";
  plugin.name = "screening/pfire";
  plugin.info = "screening: FIRE over the positions and the log radius scale at a target pressure";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &screening_pfire_creator;
  (*reg)(&plugin, lmp);
}
