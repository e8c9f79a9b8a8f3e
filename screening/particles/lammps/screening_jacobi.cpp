/* The Jacobi masses of screening/pfire's preconditioner (screening_pfire.cpp describes
   it): each local disk's mass SCALE k_i / c, k_i its diagonal contact stiffness (sum of
   dF/ddelta = 1.5 F / delta over its disk, wall and central-disk contacts) floored at
   FLOOR times the median over the disks in contact, c the largest k_i / m_i with the
   disks' own masses m_i (mass0, by tag).  No contact at all: the own masses.  Serial
   (a contact with a ghost disk would need a reverse communication). */

#include "atom.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "lammps.h"
#include "neigh_list.h"
#include "pair.h"

#include <algorithm>
#include <cmath>
#include <vector>

using namespace LAMMPS_NS;

namespace {

double extracted(LAMMPS *lmp, void *p, const char *name)
{
  if (!p) lmp->error->all(FLERR, "screening/pfire precond: {} not found", name);
  return *(double *) p;
}

// diagonal contact stiffness of every local disk (current radii and neighbour list)
std::vector<double> stiffness(LAMMPS *lmp, Fix *boundary)
{
  Atom *atom = lmp->atom;
  Pair *pair = lmp->force->pair;
  const int nlocal = atom->nlocal;
  double **x = atom->x;
  const double *radius = atom->radius;
  std::vector<double> k(nlocal, 0.0);
  int dim = 0;
  const double kn = extracted(lmp, pair->extract("screening_kn", dim), "screening_kn");
  const double r_out = extracted(lmp, boundary->extract("screening_r_out", dim), "screening_r_out");
  const double r_c = extracted(lmp, boundary->extract("screening_r_c", dim), "screening_r_c");
  const double kn_c = extracted(lmp, boundary->extract("screening_kn", dim), "screening_kn");
  const double kn_w = extracted(lmp, boundary->extract("screening_kn_wall", dim), "screening_kn_wall");
  const NeighList *list = pair->list;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1];
      const double radsum = radius[i] + radius[j];
      const double delta = radsum - std::sqrt(dx * dx + dy * dy);
      if (delta <= 0.0) continue;
      const double kc = 1.5 * kn * std::sqrt(radius[i] * radius[j] / radsum * delta);
      k[i] += kc;
      if (j < nlocal) k[j] += kc;
    }
  }
  for (int i = 0; i < nlocal; i++) {
    const double rad = radius[i], rho = std::sqrt(x[i][0] * x[i][0] + x[i][1] * x[i][1]);
    const double dw = rho + rad - r_out, dc = rad + r_c - rho;
    if (dw > 0.0) k[i] += 1.5 * kn_w * std::sqrt(rad * r_out / (r_out - rad) * dw);
    if (dc > 0.0) k[i] += 1.5 * kn_c * std::sqrt(rad * r_c / (rad + r_c) * dc);
  }
  return k;
}

}    // namespace

void screening_jacobi_masses(LAMMPS *lmp, Fix *boundary, const std::vector<double> &mass0, double floor_frac,
                             double mass_scale)
{
  Atom *atom = lmp->atom;
  const int nlocal = atom->nlocal;
  const std::vector<double> k = stiffness(lmp, boundary);
  std::vector<double> touching;
  for (int i = 0; i < nlocal; i++)
    if (k[i] > 0.0) touching.push_back(k[i]);
  double *rmass = atom->rmass;
  if (touching.empty()) {
    for (int i = 0; i < nlocal; i++) rmass[i] = mass0[atom->tag[i]];
    return;
  }
  const auto mid = touching.begin() + touching.size() / 2;
  std::nth_element(touching.begin(), mid, touching.end());
  const double kf = floor_frac * *mid;
  double c = 0.0;
  for (int i = 0; i < nlocal; i++) c = std::fmax(c, std::fmax(k[i], kf) / mass0[atom->tag[i]]);
  for (int i = 0; i < nlocal; i++) rmass[i] = mass_scale * std::fmax(k[i], kf) / c;
}
