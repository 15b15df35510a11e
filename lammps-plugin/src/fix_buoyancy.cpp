/* ----------------------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   fix buoyancy: exact spherical-cap buoyancy with water and air drag.
   See fix_buoyancy.h and doc/fix_buoyancy.rst.

   Geometry. A particle of radius R centred at height z, water level z_w:
   the depth of its lowest point below the water is h = z_w - (z - R),
   clamped to [0, 2R]; with s = h / (2R) the submerged cap holds the
   fraction f(s) = s^2 (3 - 2 s) of the sphere's volume (pi h^2 (3R - h)/3
   over 4/3 pi R^3). The particle stands for the volume V = m / rho_i, so
   its buoyant force is F = rho_w g V f(s) along +z. With dh/dz = -1 the
   potential U(z) with F = -dU/dz is the integral of F over h from 0:
     U = rho_w g V 2R (s^3 - s^4/2)   for 0 <= s <= 1,
     U = rho_w g V (h - R)            for h >= 2R (fully submerged),
     U = 0                            above the water.
------------------------------------------------------------------------- */

#include "fix_buoyancy.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "input.h"
#include "modify.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
constexpr double PI = 3.14159265358979323846;

// positive real argument, or an error naming it
double positive_arg(const char *file, int line, const char *value, const char *what, LAMMPS *lmp,
                    Error *error, bool allow_zero)
{
  const double v = utils::numeric(file, line, value, false, lmp);
  if (allow_zero ? (v < 0.0) : (v <= 0.0))
    error->all(file, line, "Fix buoyancy {} = {} must be {}", what, value,
               allow_zero ? ">= 0" : "> 0");
  return v;
}
}    // namespace

/* ---------------------------------------------------------------------- */

FixBuoyancy::FixBuoyancy(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), rho_w(0.0), rho_i(0.0), zlevel(0.0), grav(0.0), levelvar(-1), c_lin(0.0),
    c_quad(0.0), a_lin(0.0), a_quad(0.0), rho_a(0.0), rotfac(1.0), drag_water(0), drag_air(0),
    reduced(0)
{
  if (narg < 7)
    error->all(FLERR,
               "Illegal fix buoyancy command: expected fix ID group buoyancy "
               "rho_w rho_i z_w g [keyword value ...]");

  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR,
               "Fix buoyancy requires an atom style with per-atom radius and mass "
               "(e.g. atom_style sphere or bpm/sphere)");
  if (domain->dimension != 3) error->all(FLERR, "Fix buoyancy requires a 3d simulation");

  rho_w = positive_arg(FLERR, arg[3], "rho_w (water density)", lmp, error, false);
  rho_i = positive_arg(FLERR, arg[4], "rho_i (ice density)", lmp, error, false);
  if (utils::strmatch(arg[5], "^v_")) {
    levelstr = arg[5] + 2;
  } else {
    zlevel = utils::numeric(FLERR, arg[5], false, lmp);
  }
  grav = positive_arg(FLERR, arg[6], "g (gravity)", lmp, error, false);

  cur[0] = cur[1] = wind[0] = wind[1] = 0.0;

  int iarg = 7;
  while (iarg < narg) {
    const char *key = arg[iarg];
    auto need = [&](int n) {
      if (iarg + n >= narg)
        utils::missing_cmd_args(FLERR, std::string("fix buoyancy ") + key, error);
    };
    if (strcmp(key, "linear") == 0) {
      need(1);
      c_lin =
          positive_arg(FLERR, arg[iarg + 1], "linear (water drag coefficient)", lmp, error, true);
      iarg += 2;
    } else if (strcmp(key, "quadratic") == 0) {
      need(1);
      c_quad = positive_arg(FLERR, arg[iarg + 1], "quadratic (water drag C_d)", lmp, error, true);
      iarg += 2;
    } else if (strcmp(key, "current") == 0) {
      need(2);
      cur[0] = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      cur[1] = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      iarg += 3;
    } else if (strcmp(key, "air/linear") == 0) {
      need(1);
      a_lin =
          positive_arg(FLERR, arg[iarg + 1], "air/linear (air drag coefficient)", lmp, error, true);
      iarg += 2;
    } else if (strcmp(key, "air/quadratic") == 0) {
      need(2);
      a_quad = positive_arg(FLERR, arg[iarg + 1], "air/quadratic C_d", lmp, error, true);
      rho_a =
          positive_arg(FLERR, arg[iarg + 2], "air/quadratic rho_a (air density)", lmp, error, true);
      iarg += 3;
    } else if (strcmp(key, "wind") == 0) {
      need(2);
      wind[0] = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      wind[1] = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      iarg += 3;
    } else if (strcmp(key, "rotation") == 0) {
      need(1);
      rotfac =
          positive_arg(FLERR, arg[iarg + 1], "rotation (rotational drag factor)", lmp, error, true);
      iarg += 2;
    } else if (strcmp(key, "level") == 0) {
      need(1);
      if (!utils::strmatch(arg[iarg + 1], "^v_"))
        error->all(FLERR, "Fix buoyancy level = {} must be an equal-style variable v_name",
                   arg[iarg + 1]);
      levelstr = arg[iarg + 1] + 2;
      iarg += 2;
    } else {
      error->all(FLERR, "Unknown fix buoyancy keyword: {}", key);
    }
  }

  drag_water = (c_lin > 0.0 || c_quad > 0.0) ? 1 : 0;
  drag_air = (a_lin > 0.0 || a_quad > 0.0) ? 1 : 0;

  if (rho_i >= rho_w && comm->me == 0)
    error->warning(FLERR, "Fix buoyancy rho_i = {} >= rho_w = {}: the ice does not float", rho_i,
                   rho_w);

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = NVECTOR;
  global_freq = 1;
  extscalar = 1;
  extvector = -1;
  extlist = new int[NVECTOR];
  for (int k = 0; k < NVECTOR; k++) extlist[k] = 1;
  extlist[6] = 0;    // water level
  energy_global_flag = 1;
  dynamic_group_allow = 1;

  for (int k = 0; k <= NVECTOR; k++) acc[k] = acc_all[k] = 0.0;
}

/* ---------------------------------------------------------------------- */

FixBuoyancy::~FixBuoyancy()
{
  delete[] extlist;
  extlist = nullptr;
}

/* ---------------------------------------------------------------------- */

int FixBuoyancy::setmask()
{
  int mask = 0;
  mask |= POST_FORCE;
  mask |= MIN_POST_FORCE;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixBuoyancy::init()
{
  if (!levelstr.empty()) {
    levelvar = input->variable->find(levelstr.c_str());
    if (levelvar < 0)
      error->all(FLERR, "Fix buoyancy water level variable {} does not exist", levelstr);
    if (!input->variable->equalstyle(levelvar))
      error->all(FLERR, "Fix buoyancy water level variable {} is not equal-style", levelstr);
  } else {
    levelvar = -1;
  }

  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix buoyancy does not support run_style respa");

  // every particle of the group needs a positive radius and mass
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  int bad = 0;
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & groupbit) && (radius[i] <= 0.0 || rmass[i] <= 0.0)) bad++;
  int bad_all = 0;
  MPI_Allreduce(&bad, &bad_all, 1, MPI_INT, MPI_SUM, world);
  if (bad_all)
    error->all(FLERR, "Fix buoyancy: {} particle(s) of group {} have radius or mass <= 0", bad_all,
               group->names[igroup]);
}

/* ---------------------------------------------------------------------- */

void FixBuoyancy::setup(int vflag)
{
  post_force(vflag);
}

void FixBuoyancy::min_setup(int vflag)
{
  min_post_force(vflag);
}

void FixBuoyancy::post_force(int /*vflag*/)
{
  apply(1);
}

// minimization: the conservative force only (drag has no potential)
void FixBuoyancy::min_post_force(int /*vflag*/)
{
  apply(0);
}

/* ---------------------------------------------------------------------- */

void FixBuoyancy::apply(int with_drag)
{
  if (levelvar >= 0) {
    modify->clearstep_compute();
    zlevel = input->variable->compute_equal(levelvar);
    modify->addstep_compute(update->ntimestep + 1);
  }

  const double *const *const x = atom->x;
  const double *const *const v = atom->v;
  double *const *const f = atom->f;
  const double *const *const omega = atom->omega_flag ? atom->omega : nullptr;
  double *const *const torque = atom->torque_flag ? atom->torque : nullptr;
  const double *const radius = atom->radius;
  const double *const rmass = atom->rmass;
  const int *const mask = atom->mask;
  const int nlocal = atom->nlocal;

  const double zw = zlevel;
  const double bfac = rho_w * grav / rho_i;    // buoyant force per unit mass, fully submerged
  const int water = with_drag && drag_water;
  const int air = with_drag && drag_air;
  const int rot = (omega && torque && rotfac > 0.0);

  double energy = 0.0, fbuoy = 0.0, vsub = 0.0, nwet = 0.0;
  double fdrag[3] = {0.0, 0.0, 0.0};

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double r = radius[i];
    const double h = zw - x[i][2] + r;    // depth of the lowest point
    double frac;
    if (h <= 0.0) {
      frac = 0.0;
    } else {
      const double d = 2.0 * r;
      const double mb = bfac * rmass[i];    // rho_w g V
      if (h >= d) {
        frac = 1.0;
        energy += mb * (h - r);
      } else {
        const double s = h / d;
        frac = fraction(s);
        energy += mb * d * fraction_integral(s);
      }
      const double fz = mb * frac;
      f[i][2] += fz;
      fbuoy += fz;
      vsub += frac * rmass[i] / rho_i;
      nwet += 1.0;
    }

    if (!(water || air)) continue;

    // drag: F = -(exposed fraction) A (c_lin + 1/2 rho C_d |u|) u, u = v - flow,
    // torque = -rotfac (exposed fraction) A R^2 (c_lin + 1/2 rho C_d R |w|) w
    const double area = PI * r * r;
    const double *vi = v[i];
    for (int medium = 0; medium < 2; medium++) {
      double expo, cl, cq, rho;
      const double *flow;
      if (medium == 0) {
        if (!water || frac <= 0.0) continue;
        expo = frac;
        cl = c_lin;
        cq = c_quad;
        rho = rho_w;
        flow = cur;
      } else {
        if (!air || frac >= 1.0) continue;
        expo = 1.0 - frac;
        cl = a_lin;
        cq = a_quad;
        rho = rho_a;
        flow = wind;
      }
      const double ux = vi[0] - flow[0];
      const double uy = vi[1] - flow[1];
      const double uz = vi[2];
      const double ea = expo * area;
      double k = cl;
      if (cq > 0.0) k += 0.5 * rho * cq * std::sqrt(ux * ux + uy * uy + uz * uz);
      k *= ea;
      const double fx = -k * ux, fy = -k * uy, fzd = -k * uz;
      f[i][0] += fx;
      f[i][1] += fy;
      f[i][2] += fzd;
      fdrag[0] += fx;
      fdrag[1] += fy;
      fdrag[2] += fzd;
      if (rot) {
        const double *w = omega[i];
        double kr = cl;
        if (cq > 0.0) kr += 0.5 * rho * cq * r * std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        kr *= rotfac * ea * r * r;
        torque[i][0] -= kr * w[0];
        torque[i][1] -= kr * w[1];
        torque[i][2] -= kr * w[2];
      }
    }
  }

  acc[0] = energy;
  acc[1] = fbuoy;
  acc[2] = vsub;
  acc[3] = nwet;
  acc[4] = fdrag[0];
  acc[5] = fdrag[1];
  acc[6] = fdrag[2];
  acc[7] = zw;
  reduced = 0;
}

/* ---------------------------------------------------------------------- */

void FixBuoyancy::reduce()
{
  if (reduced) return;
  MPI_Allreduce(acc, acc_all, NVECTOR, MPI_DOUBLE, MPI_SUM, world);
  acc_all[NVECTOR] = zlevel;
  reduced = 1;
}

/* ----------------------------------------------------------------------
   buoyancy potential energy of the group
------------------------------------------------------------------------- */

double FixBuoyancy::compute_scalar()
{
  reduce();
  return acc_all[0];
}

/* ----------------------------------------------------------------------
   0: total buoyant force, 1: submerged volume, 2: particles touching water,
   3-5: total drag force (x, y, z), 6: water level
------------------------------------------------------------------------- */

double FixBuoyancy::compute_vector(int n)
{
  if (n < 0 || n >= NVECTOR) return 0.0;
  if (n == NVECTOR - 1) return zlevel;
  reduce();
  return acc_all[n + 1];
}
