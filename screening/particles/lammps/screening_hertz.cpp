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
       per-atom radii (atom_style sphere).
       Threads: with `package omp N` (the -pk omp N of the package's omp_threads
       parameter) and a plugin compiled with OpenMP the loop runs on N threads with
       per-thread force buffers (the sum of a force in another order: equal to the
       serial one to rounding, not bit for bit); otherwise, and always by default, on one.
       The count in use is the LAMMPS variable screening_pair_threads.
       The cutoff is 2 max(R), taken at the start of every run or minimisation, so
       `set ... diameter` between runs is safe (radii must not change during a run).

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

#include "input.h"
#include "modify.h"
#include "variable.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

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
    // the threaded loop tallies the global energy and the f.r virial only
    if (nthreads > 1 && !eflag_atom && !vflag_atom && (!vflag_global || vflag_fdotr))
      compute_threaded();
    else
      compute_serial();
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
    // threads only when asked for explicitly (package omp N, i.e. the omp_threads
    // parameter): never by default, whatever OMP_NUM_THREADS says
#if defined(_OPENMP)
    nthreads = modify->get_fix_by_id("package_omp") ? comm->nthreads : 1;
#else
    nthreads = 1;
#endif
    input->variable->set(fmt::format("screening_pair_threads equal {}", nthreads));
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
    if (strcmp(name, "screening_kn") == 0) return (void *) &kn;
    return nullptr;
  }

 private:
  double kn, gamma_n, cut;
  double virial_sum = 0.0;
  int nthreads = 1;
  std::vector<double> fthr;          // per-thread force buffers, nthreads x nall x 3
  std::vector<double> part;          // per-thread virial and energy partial sums

  // the force of the pair (i, j), fpair the factor of (x_i - x_j); false without contact
  inline bool contact(double *const *x, const double *radius, int i, int j, double &delx, double &dely,
                      double &delz, double &fpair, double &fmag, double &r, double &delta, bool &coincident) const
  {
    delx = x[i][0] - x[j][0];
    dely = x[i][1] - x[j][1];
    delz = x[i][2] - x[j][2];
    const double rsq = delx * delx + dely * dely + delz * delz;
    const double radsum = radius[i] + radius[j];
    if (rsq >= radsum * radsum) return false;
    if (rsq == 0.0) {
      coincident = true;
      return false;
    }
    r = std::sqrt(rsq);
    delta = radsum - r;
    const double poly = std::sqrt(radius[i] * radius[j] / radsum * delta);
    fmag = kn * poly * delta;
    fpair = fmag / r;
    if (gamma_n > 0.0) {
      // gran/hertz/history's normal damping, same expression and sign
      double **v = atom->v;
      const double *rmass = atom->rmass;
      const double vnnr = (v[i][0] - v[j][0]) * delx + (v[i][1] - v[j][1]) * dely + (v[i][2] - v[j][2]) * delz;
      const double meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
      fpair -= meff * gamma_n * vnnr / rsq * poly;
    }
    return true;
  }

  void compute_serial()
  {
    double **f = atom->f;
    double *const *x = atom->x;
    const double *radius = atom->radius;
    const int nlocal = atom->nlocal;
    const int newton_pair = force->newton_pair;
    double evdwl = 0.0;
    bool coincident = false;
    virial_sum = 0.0;
    for (int ii = 0; ii < list->inum; ii++) {
      const int i = list->ilist[ii];
      const int *jlist = list->firstneigh[i];
      const int jnum = list->numneigh[i];
      double fxi = 0.0, fyi = 0.0, fzi = 0.0;
      for (int jj = 0; jj < jnum; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        double delx, dely, delz, fpair, fmag, r, delta;
        if (!contact(x, radius, i, j, delx, dely, delz, fpair, fmag, r, delta, coincident)) {
          if (coincident) error->one(FLERR, "screening/hertz: two disks at the same position");
          continue;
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
          if (eflag_either) evdwl = 0.4 * fmag * delta;
          ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair, delx, dely, delz);
        }
      }
      f[i][0] += fxi;
      f[i][1] += fyi;
      f[i][2] += fzi;
    }
  }

  // the same loop on nthreads threads: each writes its own force buffer (static
  // schedule), the buffers and the partial sums are added in thread order, so the
  // result is deterministic for a given thread count
  void compute_threaded()
  {
    double **f = atom->f;
    double *const *x = atom->x;
    const double *radius = atom->radius;
    const int nlocal = atom->nlocal;
    const int newton_pair = force->newton_pair;
    const int nall = nlocal + (newton_pair ? atom->nghost : 0);
    const int nt = nthreads;
    fthr.resize((size_t) nt * nall * 3);
    part.assign(2 * nt, 0.0);
    int bad = 0;
#if defined(_OPENMP)
#pragma omp parallel num_threads(nt) reduction(| : bad)
#endif
    {
#if defined(_OPENMP)
      const int t = omp_get_thread_num();
#else
      const int t = 0;
#endif
      double *ft = fthr.data() + (size_t) t * nall * 3;
      std::fill(ft, ft + (size_t) nall * 3, 0.0);
      double w = 0.0, e = 0.0;
      bool coincident = false;
#if defined(_OPENMP)
#pragma omp for schedule(static)
#endif
      for (int ii = 0; ii < list->inum; ii++) {
        const int i = list->ilist[ii];
        const int *jlist = list->firstneigh[i];
        const int jnum = list->numneigh[i];
        double fxi = 0.0, fyi = 0.0, fzi = 0.0;
        for (int jj = 0; jj < jnum; jj++) {
          const int j = jlist[jj] & NEIGHMASK;
          double delx, dely, delz, fpair, fmag, r, delta;
          if (!contact(x, radius, i, j, delx, dely, delz, fpair, fmag, r, delta, coincident)) continue;
          const double share = (newton_pair || j < nlocal) ? 1.0 : 0.5;
          w += share * fmag * r;
          e += share * 0.4 * fmag * delta;
          fxi += delx * fpair;
          fyi += dely * fpair;
          fzi += delz * fpair;
          if (newton_pair || j < nlocal) {
            ft[3 * j] -= delx * fpair;
            ft[3 * j + 1] -= dely * fpair;
            ft[3 * j + 2] -= delz * fpair;
          }
        }
        ft[3 * i] += fxi;
        ft[3 * i + 1] += fyi;
        ft[3 * i + 2] += fzi;
      }
      part[2 * t] = w;
      part[2 * t + 1] = e;
      bad |= coincident ? 1 : 0;
    }
    if (bad) error->one(FLERR, "screening/hertz: two disks at the same position");
#if defined(_OPENMP)
#pragma omp parallel for num_threads(nt) schedule(static)
#endif
    for (int i = 0; i < nall; i++)
      for (int t = 0; t < nt; t++) {
        const double *ft = fthr.data() + (size_t) t * nall * 3 + 3 * i;
        f[i][0] += ft[0];
        f[i][1] += ft[1];
        f[i][2] += ft[2];
      }
    virial_sum = 0.0;
    double e = 0.0;
    for (int t = 0; t < nt; t++) {
      virial_sum += part[2 * t];
      e += part[2 * t + 1];
    }
    if (eflag_global) eng_vdwl += e;
  }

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

Pair *pair_creator(LAMMPS *lmp)
{
  return new PairScreeningHertz(lmp);
}

}    // namespace

// compiled into the same library: fix screening/annulus (screening_annulus.cpp) and the
// command screening/pfire (screening_pfire.cpp)
Fix *screening_annulus_creator(LAMMPS *lmp, int narg, char **arg);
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
  plugin.creator.v2 = (lammpsplugin_factory2 *) &screening_annulus_creator;
  (*reg)(&plugin, lmp);

  plugin.style = "command";
  plugin.name = "screening/pfire";
  plugin.info = "screening: FIRE over the positions and the log radius scale at a target pressure";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &screening_pfire_creator;
  (*reg)(&plugin, lmp);
}
