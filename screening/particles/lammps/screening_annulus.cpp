/* fix screening/annulus of the screening plugin (registered in screening_hertz.cpp,
   whose header describes it): the Hertz wall and central disk of the annulus. */

#include "atom.h"
#include "error.h"
#include "fix.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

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
    // read by screening/pfire's preconditioner
    if (strcmp(name, "screening_r_out") == 0) return (void *) &r_out;
    if (strcmp(name, "screening_r_c") == 0) return (void *) &r_c;
    if (strcmp(name, "screening_kn") == 0) return (void *) &kn;
    if (strcmp(name, "screening_kn_wall") == 0) return (void *) &kn_wall;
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

}    // namespace

Fix *screening_annulus_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixScreeningAnnulus(lmp, narg, arg);
}
