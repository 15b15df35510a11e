/* ----------------------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   bond_style hidem/beam -- where the beam force is computed.

   Notation for one bond, always taken from its lower-tag end "lo" to its
   higher-tag end "hi" so that both ranks of a bond shared across ranks
   compute it identically:
     r = x_hi - x_lo, L = |r|, e = r/L            chord
     N = R(q_atom) R(qB)                          nodal triad of an end: its
                                                  columns a (material bond
                                                  axis), b, c; N_lo = N_hi = the
                                                  bond frame when it formed
   Elastic energy (A = w^2, I = w^4/12, J per `torsion`, G = E/(2(1+nu))):
     U = EA/(2 L0) (L - L0)^2
       + EI/L0 (2 u_lo.u_lo + 2 u_lo.u_hi + 2 u_hi.u_hi),  u = e x a
       + GJ/(2 L0) s^2,                  s = (c_lo.b_hi - b_lo.c_hi)/2
   u is the (sine of the) rotation of an end's material axis off the chord,
   s the (sine of the) relative twist, so for small deformations U is the
   quadratic form of the 12x12 Euler-Bernoulli stiffness matrix (axial EA/L,
   transverse 12EI/L^3, coupling 6EI/L^2, bending 4EI/L and 2EI/L, torsion
   GJ/L). Forces and torques below are the exact gradients of U.
------------------------------------------------------------------------- */

#include "bond_hidem_beam.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_hidem_beam_store.h"
#include "force.h"
#include "hidem_math.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace HidemMath;

static constexpr double SAINT_VENANT_J = 0.1406;    // J/w^4 of a square section

struct BondHidemBeam::Eval {
  double r[3];          // x_hi - x_lo
  double L, L0;
  double strain;        // (L - L0)/L0
  double dtheta;        // rotation measure (rad)
  double tension;       // max(L - L0, 0)
  double energy;        // elastic energy
  double f_hi[3];       // force on hi (force on lo is -f_hi)
  double t_lo[3], t_hi[3];
};

/* ---------------------------------------------------------------------- */

BondHidemBeam::BondHidemBeam(LAMMPS *_lmp) :
    Bond(_lmp), youngs(nullptr), poisson(nullptr), width(nullptr), eps_crit(nullptr),
    alpha(nullptr), gamma_n(nullptr), gamma_s(nullptr), gamma_r(nullptr), gamma_t(nullptr),
    breakable(nullptr), rotmode(nullptr), torsion(nullptr), ea(nullptr), ei(nullptr), gj(nullptr),
    store(nullptr), slotmap(nullptr), maxslotmap(0), logevery(100), r0max(0.0)
{
  partial_flag = 1;    // broken bonds are kept with type 0
  writedata = 1;
  reinitflag = 0;
  single_extra = 4;
  svector = new double[single_extra];
}

/* ---------------------------------------------------------------------- */

BondHidemBeam::~BondHidemBeam()
{
  delete[] svector;
  memory->destroy(slotmap);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(youngs);
    memory->destroy(poisson);
    memory->destroy(width);
    memory->destroy(eps_crit);
    memory->destroy(alpha);
    memory->destroy(gamma_n);
    memory->destroy(gamma_s);
    memory->destroy(gamma_r);
    memory->destroy(gamma_t);
    memory->destroy(breakable);
    memory->destroy(rotmode);
    memory->destroy(torsion);
    memory->destroy(ea);
    memory->destroy(ei);
    memory->destroy(gj);
  }
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::allocate()
{
  allocated = 1;
  const int np1 = atom->nbondtypes + 1;
  memory->create(setflag, np1, "bond:setflag");
  memory->create(youngs, np1, "bond:youngs");
  memory->create(poisson, np1, "bond:poisson");
  memory->create(width, np1, "bond:width");
  memory->create(eps_crit, np1, "bond:eps_crit");
  memory->create(alpha, np1, "bond:alpha");
  memory->create(gamma_n, np1, "bond:gamma_n");
  memory->create(gamma_s, np1, "bond:gamma_s");
  memory->create(gamma_r, np1, "bond:gamma_r");
  memory->create(gamma_t, np1, "bond:gamma_t");
  memory->create(breakable, np1, "bond:breakable");
  memory->create(rotmode, np1, "bond:rotmode");
  memory->create(torsion, np1, "bond:torsion");
  memory->create(ea, np1, "bond:ea");
  memory->create(ei, np1, "bond:ei");
  memory->create(gj, np1, "bond:gj");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
}

/* ----------------------------------------------------------------------
   the slot m of the bond (i1,i2,type) in i1's bond list, -1 if none
------------------------------------------------------------------------- */

int BondHidemBeam::find_slot(int i1, int i2, int type)
{
  const tagint t2 = atom->tag[i2];
  const int nb = atom->num_bond[i1];
  tagint *ba = atom->bond_atom[i1];
  int *bt = atom->bond_type[i1];
  for (int m = 0; m < nb; m++)
    if (ba[m] == t2 && bt[m] == type) return m;
  return -1;
}

/* ----------------------------------------------------------------------
   reference state of a new bond from the current configuration
------------------------------------------------------------------------- */

void BondHidemBeam::init_reference(double *s, int ilo, int ihi)
{
  double **x = atom->x;
  double **quat = atom->quat;
  double r[3] = {x[ihi][0] - x[ilo][0], x[ihi][1] - x[ilo][1], x[ihi][2] - x[ilo][2]};
  const double L = std::sqrt(dot3(r, r));
  if (!(L > 0.0) || !std::isfinite(L))
    error->one(FLERR, "Bond hidem/beam: bond {}-{} has length {} when it forms", atom->tag[ilo],
               atom->tag[ihi], L);

  // bond frame: e along the chord, t2 and t3 any right-handed perpendiculars
  double e[3] = {r[0] / L, r[1] / L, r[2] / L};
  int k = 0;
  if (std::fabs(e[1]) < std::fabs(e[k])) k = 1;
  if (std::fabs(e[2]) < std::fabs(e[k])) k = 2;
  double t2[3] = {-e[k] * e[0], -e[k] * e[1], -e[k] * e[2]};
  t2[k] += 1.0;
  const double n2 = 1.0 / std::sqrt(dot3(t2, t2));
  t2[0] *= n2;
  t2[1] *= n2;
  t2[2] *= n2;
  double t3[3];
  cross3(e, t2, t3);
  double qframe[4];
  quat_from_columns(e, t2, t3, qframe);

  double qlo[4] = {quat[ilo][0], quat[ilo][1], quat[ilo][2], quat[ilo][3]};
  double qhi[4] = {quat[ihi][0], quat[ihi][1], quat[ihi][2], quat[ihi][3]};
  qnormalize(qlo);
  qnormalize(qhi);
  s[FixHidemBeamStore::R0] = L;
  qconjmul(qlo, qframe, &s[FixHidemBeamStore::QLO]);
  qconjmul(qhi, qframe, &s[FixHidemBeamStore::QHI]);
  if (L > r0max) r0max = L;
}

/* ----------------------------------------------------------------------
   elastic (and, with want_forces > 1, damping) response of one bond
------------------------------------------------------------------------- */

void BondHidemBeam::evaluate(int type, const double *s, int ilo, int ihi, Eval &ev,
                             int want_forces)
{
  double **x = atom->x;
  double **quat = atom->quat;

  ev.r[0] = x[ihi][0] - x[ilo][0];
  ev.r[1] = x[ihi][1] - x[ilo][1];
  ev.r[2] = x[ihi][2] - x[ilo][2];
  const double L = std::sqrt(dot3(ev.r, ev.r));
  const double L0 = s[FixHidemBeamStore::R0];
  const double rinv = 1.0 / L;
  const double e[3] = {ev.r[0] * rinv, ev.r[1] * rinv, ev.r[2] * rinv};
  ev.L = L;
  ev.L0 = L0;
  const double dL = L - L0;
  ev.strain = dL / L0;
  ev.tension = dL > 0.0 ? dL : 0.0;

  // nodal triads of both ends
  double Qlo[4], Qhi[4];
  qmul(quat[ilo], &s[FixHidemBeamStore::QLO], Qlo);
  qmul(quat[ihi], &s[FixHidemBeamStore::QHI], Qhi);

  // relative rotation since the bond formed: Qlo^* Qhi
  double qrel[4];
  qconjmul(Qlo, Qhi, qrel);
  if (rotmode[type] == ROT_ANGLE) {
    ev.dtheta = qangle(qrel);
  } else {
    // HiDEM: largest space-frame component of the relative rotation vector
    const double sn = std::sqrt(qrel[1] * qrel[1] + qrel[2] * qrel[2] + qrel[3] * qrel[3]);
    const double th = 2.0 * std::atan2(sn, std::fabs(qrel[0]));
    const double sc = (sn > 0.0 ? th / sn : 2.0) * (qrel[0] < 0.0 ? -1.0 : 1.0);
    double a[3], b[3], c[3];
    qcolumns(Qlo, a, b, c);
    double rv[3];
    for (int d = 0; d < 3; d++) rv[d] = sc * (qrel[1] * a[d] + qrel[2] * b[d] + qrel[3] * c[d]);
    ev.dtheta = std::fmax(std::fabs(rv[0]), std::fmax(std::fabs(rv[1]), std::fabs(rv[2])));
  }
  if (!want_forces) return;

  double alo[3], blo[3], clo[3], ahi[3], bhi[3], chi[3];
  qcolumns(Qlo, alo, blo, clo);
  qcolumns(Qhi, ahi, bhi, chi);

  const double L0inv = 1.0 / L0;
  const double ka = ea[type] * L0inv;
  const double kb = ei[type] * L0inv;
  const double kt = gj[type] * L0inv;

  // axial
  const double fax = ka * dL;
  double energy = 0.5 * ka * dL * dL;

  // bending: u = e x a, g = dU/du
  double ulo[3], uhi[3];
  cross3(e, alo, ulo);
  cross3(e, ahi, uhi);
  double glo[3], ghi[3];
  for (int d = 0; d < 3; d++) {
    glo[d] = kb * (4.0 * ulo[d] + 2.0 * uhi[d]);
    ghi[d] = kb * (2.0 * ulo[d] + 4.0 * uhi[d]);
  }
  energy += kb * 2.0 * (dot3(ulo, ulo) + dot3(ulo, uhi) + dot3(uhi, uhi));

  // torque on an end from bending: -a x (g x e)
  double tmp[3], tlo[3], thi[3];
  cross3(glo, e, tmp);
  cross3(alo, tmp, tlo);
  cross3(ghi, e, tmp);
  cross3(ahi, tmp, thi);
  // chord force from bending: -(I - e e^T)(a_lo x g_lo + a_hi x g_hi)/L on hi
  double h[3], h2[3];
  cross3(alo, glo, h);
  cross3(ahi, ghi, h2);
  for (int d = 0; d < 3; d++) h[d] += h2[d];
  const double he = dot3(h, e);

  // twist: s = (c_lo.b_hi - b_lo.c_hi)/2, ds = (dw_lo - dw_hi).tw
  const double stw = 0.5 * (dot3(clo, bhi) - dot3(blo, chi));
  double tw[3], tw2[3];
  cross3(clo, bhi, tw);
  cross3(blo, chi, tw2);
  const double ct = kt * stw * 0.5;
  energy += 0.5 * kt * stw * stw;

  for (int d = 0; d < 3; d++) {
    const double twd = ct * (tw[d] - tw2[d]);
    ev.f_hi[d] = -fax * e[d] - (h[d] - he * e[d]) * rinv;
    ev.t_lo[d] = -tlo[d] - twd;
    ev.t_hi[d] = -thi[d] + twd;
  }
  ev.energy = energy;

  if (want_forces < 2) return;

  // damping of relative motion: normal, shear (rigid rotation removed),
  // rolling and twisting; each conserves linear and angular momentum
  const double gn = gamma_n[type], gs = gamma_s[type], gr = gamma_r[type], gt = gamma_t[type];
  if (gn == 0.0 && gs == 0.0 && gr == 0.0 && gt == 0.0) return;
  double **v = atom->v;
  double **omega = atom->omega;
  double vrel[3], wavg[3], wrel[3];
  for (int d = 0; d < 3; d++) {
    vrel[d] = v[ihi][d] - v[ilo][d];
    wavg[d] = 0.5 * (omega[ihi][d] + omega[ilo][d]);
    wrel[d] = omega[ihi][d] - omega[ilo][d];
  }
  const double vn = dot3(vrel, e);
  double wr[3], vt[3];
  cross3(wavg, ev.r, wr);
  double fs[3], rxfs[3];
  for (int d = 0; d < 3; d++) {
    vt[d] = vrel[d] - vn * e[d] - wr[d];
    fs[d] = -gs * vt[d];
  }
  cross3(ev.r, fs, rxfs);
  const double wt = dot3(wrel, e);
  for (int d = 0; d < 3; d++) {
    ev.f_hi[d] += -gn * vn * e[d] + fs[d];
    const double troll = gr * (wrel[d] - wt * e[d]) + gt * wt * e[d];
    ev.t_lo[d] += -0.5 * rxfs[d] + troll;
    ev.t_hi[d] += -0.5 * rxfs[d] - troll;
  }
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  if (!store) error->all(FLERR, "Bond hidem/beam: no reference store, init_style was not called");

  double **x = atom->x;
  double **f = atom->f;
  double **torque = atom->torque;
  tagint *tag = atom->tag;
  int *num_bond = atom->num_bond;
  tagint **bond_atom = atom->bond_atom;
  int **bond_type = atom->bond_type;
  const int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;
  const int can_break = (update->setupflag == 0);

  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  if (nbondlist > maxslotmap) {
    maxslotmap = nbondlist + nbondlist / 4 + 16;
    memory->destroy(slotmap);
    memory->create(slotmap, maxslotmap, "hidem/beam:slotmap");
    for (int n = 0; n < maxslotmap; n++) slotmap[n] = -1;
  }

  Eval ev;
  for (int n = 0; n < nbondlist; n++) {
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    const int i1 = bondlist[n][0];
    const int i2 = bondlist[n][1];

    // slot of this bond in i1's bond list: cached, checked, searched if stale
    int m = slotmap[n];
    if (m < 0 || m >= num_bond[i1] || bond_atom[i1][m] != tag[i2] || bond_type[i1][m] != type) {
      m = find_slot(i1, i2, type);
      if (m < 0)
        error->one(FLERR, "Bond hidem/beam: bond {}-{} of type {} is not in the bond list of atom {}",
                   tag[i1], tag[i2], type, tag[i1]);
      slotmap[n] = m;
    }
    double *s = store->slot(i1, m);

    int ilo = i1, ihi = i2;
    if (tag[i2] < tag[i1]) {
      ilo = i2;
      ihi = i1;
    }
    if (!(s[FixHidemBeamStore::R0] > 0.0) ||
        s[FixHidemBeamStore::PARTNER] != static_cast<double>(tag[i2])) {
      init_reference(s, ilo, ihi);
      s[FixHidemBeamStore::PARTNER] = static_cast<double>(tag[i2]);
      // newton_bond off keeps a copy of the bond on each end; when both ends
      // are here, only i1's is in the bond list: give the other one the same
      // reference now, before the atoms may part to different ranks
      if (!newton_bond && i2 < nlocal) {
        const int m2 = find_slot(i2, i1, type);
        if (m2 >= 0) {
          double *s2 = store->slot(i2, m2);
          for (int k = 0; k < FixHidemBeamStore::NDATA; k++) s2[k] = s[k];
          s2[FixHidemBeamStore::PARTNER] = static_cast<double>(tag[i1]);
        }
      }
    }

    evaluate(type, s, ilo, ihi, ev, 2);

    // fracture: max(dL,0) + alpha |dtheta| > eps_c L0, in the step it happens
    const double limit = eps_crit[type] * ev.L0;
    const double rot_term = alpha[type] * ev.dtheta;
    if (can_break && breakable[type] && ev.tension + rot_term > limit) {
      bondlist[n][2] = 0;
      bond_type[i1][m] = 0;
      if (i2 < nlocal) {
        const int m2 = find_slot(i2, i1, type);
        if (m2 >= 0) bond_type[i2][m2] = 0;
      }
      // count once: the owner with newton_bond on, the lower tag without
      if (newton_bond || i2 < nlocal || tag[i1] < tag[i2]) {
        const double rec[FixHidemBeamStore::NRECORD] = {
            static_cast<double>(update->ntimestep),
            static_cast<double>(tag[ilo]),
            static_cast<double>(tag[ihi]),
            x[ilo][0] + 0.5 * ev.r[0],
            x[ilo][1] + 0.5 * ev.r[1],
            x[ilo][2] + 0.5 * ev.r[2],
            ev.strain,
            ev.dtheta,
            ev.tension / limit,
            rot_term / limit,
            static_cast<double>(type)};
        store->record_break(rec, ev.tension >= rot_term);
      }
      continue;
    }

    const double check = ev.f_hi[0] + ev.f_hi[1] + ev.f_hi[2] + ev.t_lo[0] + ev.t_lo[1] +
        ev.t_lo[2] + ev.t_hi[0] + ev.t_hi[1] + ev.t_hi[2] + ev.energy;
    if (!std::isfinite(check))
      error->one(FLERR,
                 "Bond hidem/beam: non-finite force on bond {}-{} (type {}) at step {}: "
                 "length {} m, rest length {}; the time step is likely too large",
                 tag[ilo], tag[ihi], type, update->ntimestep, ev.L, ev.L0);

    if (newton_bond || ilo < nlocal) {
      f[ilo][0] -= ev.f_hi[0];
      f[ilo][1] -= ev.f_hi[1];
      f[ilo][2] -= ev.f_hi[2];
      torque[ilo][0] += ev.t_lo[0];
      torque[ilo][1] += ev.t_lo[1];
      torque[ilo][2] += ev.t_lo[2];
    }
    if (newton_bond || ihi < nlocal) {
      f[ihi][0] += ev.f_hi[0];
      f[ihi][1] += ev.f_hi[1];
      f[ihi][2] += ev.f_hi[2];
      torque[ihi][0] += ev.t_hi[0];
      torque[ihi][1] += ev.t_hi[1];
      torque[ihi][2] += ev.t_hi[2];
    }

    if (evflag) {
      // force on i1 and del = x_i1 - x_i2, as ev_tally_xyz expects
      const double sgn = (i1 == ilo) ? -1.0 : 1.0;
      ev_tally_xyz(i1, i2, nlocal, newton_bond, ev.energy, sgn * ev.f_hi[0], sgn * ev.f_hi[1],
                   sgn * ev.f_hi[2], sgn * ev.r[0], sgn * ev.r[1], sgn * ev.r[2]);
    }
  }
}

/* ----------------------------------------------------------------------
   bond_style hidem/beam [log FILE | log/append FILE] [log/every N]
------------------------------------------------------------------------- */

void BondHidemBeam::settings(int narg, char **arg)
{
  int iarg = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "log") == 0 || strcmp(arg[iarg], "log/append") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Bond style hidem/beam: keyword {} needs a file name", arg[iarg]);
      logfile = arg[iarg + 1];
      if (strcmp(arg[iarg], "log/append") == 0) logfile = "+" + logfile;
      iarg += 2;
    } else if (strcmp(arg[iarg], "log/every") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Bond style hidem/beam: keyword log/every needs a value");
      logevery = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (logevery < 1)
        error->all(FLERR, "Bond style hidem/beam: log/every must be >= 1, got {}", logevery);
      iarg += 2;
    } else {
      error->all(FLERR, "Bond style hidem/beam: unknown keyword {} (expected log, log/append, log/every)",
                 arg[iarg]);
    }
  }
}

/* ----------------------------------------------------------------------
   bond_coeff type E nu w eps_c alpha [damp gn gs gr gt] [break yes|no]
              [rotation angle|maxcomp] [torsion hidem|saint-venant]
------------------------------------------------------------------------- */

void BondHidemBeam::coeff(int narg, char **arg)
{
  if (narg < 6)
    error->all(FLERR,
               "Incorrect number of args for bond_coeff hidem/beam: got {}, expected "
               "type E nu w eps_c alpha [keyword value ...]",
               narg);
  if (!allocated) allocate();

  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nbondtypes, ilo, ihi, error);

  const double E = utils::numeric(FLERR, arg[1], false, lmp);
  const double nu = utils::numeric(FLERR, arg[2], false, lmp);
  const double w = utils::numeric(FLERR, arg[3], false, lmp);
  const double ec = utils::numeric(FLERR, arg[4], false, lmp);
  const double al = utils::numeric(FLERR, arg[5], false, lmp);
  if (!(E > 0.0)) error->all(FLERR, "Bond hidem/beam: Young's modulus E must be > 0, got {}", E);
  if (!(nu > -1.0 && nu < 0.5))
    error->all(FLERR, "Bond hidem/beam: Poisson ratio nu must be in (-1, 0.5), got {}", nu);
  if (!(w > 0.0)) error->all(FLERR, "Bond hidem/beam: beam width w must be > 0, got {}", w);
  if (!(ec > 0.0)) error->all(FLERR, "Bond hidem/beam: critical strain eps_c must be > 0, got {}", ec);
  if (!(al >= 0.0)) error->all(FLERR, "Bond hidem/beam: rotation coefficient alpha must be >= 0, got {}", al);

  double gn = 0.0, gs = 0.0, gr = 0.0, gt = 0.0;
  int brk = 1, rot = ROT_ANGLE, tor = TORSION_HIDEM;
  int iarg = 6;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "damp") == 0) {
      if (iarg + 5 > narg)
        error->all(FLERR, "Bond hidem/beam: keyword damp needs 4 values (normal shear roll twist)");
      gn = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      gs = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      gr = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      gt = utils::numeric(FLERR, arg[iarg + 4], false, lmp);
      if (gn < 0.0 || gs < 0.0 || gr < 0.0 || gt < 0.0)
        error->all(FLERR, "Bond hidem/beam: damp coefficients must be >= 0, got {} {} {} {}", gn, gs,
                   gr, gt);
      iarg += 5;
    } else if (strcmp(arg[iarg], "break") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Bond hidem/beam: keyword break needs yes or no");
      brk = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "rotation") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Bond hidem/beam: keyword rotation needs angle or maxcomp");
      if (strcmp(arg[iarg + 1], "angle") == 0)
        rot = ROT_ANGLE;
      else if (strcmp(arg[iarg + 1], "maxcomp") == 0)
        rot = ROT_MAXCOMP;
      else
        error->all(FLERR, "Bond hidem/beam: rotation must be angle or maxcomp, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "torsion") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Bond hidem/beam: keyword torsion needs hidem or saint-venant");
      if (strcmp(arg[iarg + 1], "hidem") == 0)
        tor = TORSION_HIDEM;
      else if (strcmp(arg[iarg + 1], "saint-venant") == 0)
        tor = TORSION_SAINT_VENANT;
      else
        error->all(FLERR, "Bond hidem/beam: torsion must be hidem or saint-venant, got {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR,
                 "Bond hidem/beam: unknown bond_coeff keyword {} (expected damp, break, rotation, "
                 "torsion)",
                 arg[iarg]);
    }
  }

  const double A = w * w;
  const double I = w * w * w * w / 12.0;
  const double J = (tor == TORSION_HIDEM ? 1.0 / 6.0 : SAINT_VENANT_J) * w * w * w * w;
  const double G = E / (2.0 * (1.0 + nu));

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    youngs[i] = E;
    poisson[i] = nu;
    width[i] = w;
    eps_crit[i] = ec;
    alpha[i] = al;
    gamma_n[i] = gn;
    gamma_s[i] = gs;
    gamma_r[i] = gr;
    gamma_t[i] = gt;
    breakable[i] = brk;
    rotmode[i] = rot;
    torsion[i] = tor;
    ea[i] = E * A;
    ei[i] = E * I;
    gj[i] = G * J;
    setflag[i] = 1;
    count++;
  }
  if (count == 0) error->all(FLERR, "Incorrect args for bond coefficients: no bond type in {}", arg[0]);
  if (domain->box_exist && atom->molecular) make_store();
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::init_style()
{
  if (!atom->quat_flag || !atom->omega_flag || !atom->torque_flag || !atom->radius_flag)
    error->all(FLERR,
               "Bond hidem/beam requires atom style bpm/sphere (per-atom quat, omega, torque, "
               "radius); this atom style has not all of them");
  if (!comm->ghost_velocity)
    error->all(FLERR,
               "Bond hidem/beam requires ghost atoms to carry velocity and orientation: "
               "use comm_modify vel yes");
  if (domain->dimension != 3) error->all(FLERR, "Bond hidem/beam requires a 3d simulation");

  make_store();
  store->open_log(logfile, logevery);
}

/* ----------------------------------------------------------------------
   the internal fix "hidem_beam" that holds the per-bond reference state;
   made at the first bond_coeff (so thermo can name f_hidem_beam) or, after
   read_restart, at the first run (so it picks up its per-atom restart data)
------------------------------------------------------------------------- */

void BondHidemBeam::make_store()
{
  auto ifix = modify->get_fix_by_id("hidem_beam");
  if (!ifix) ifix = modify->add_fix("hidem_beam all HIDEM/BEAM/STORE");
  store = dynamic_cast<FixHidemBeamStore *>(ifix);
  if (!store)
    error->all(FLERR, "Bond hidem/beam: fix ID hidem_beam is taken by a fix of style {}",
               ifix->style);
}

/* ---------------------------------------------------------------------- */

double BondHidemBeam::equilibrium_distance(int /*type*/)
{
  // rest lengths are per bond; the longest seen so far on this rank
  return r0max;
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::write_restart(FILE *fp)
{
  const int n = atom->nbondtypes;
  fwrite(&youngs[1], sizeof(double), n, fp);
  fwrite(&poisson[1], sizeof(double), n, fp);
  fwrite(&width[1], sizeof(double), n, fp);
  fwrite(&eps_crit[1], sizeof(double), n, fp);
  fwrite(&alpha[1], sizeof(double), n, fp);
  fwrite(&gamma_n[1], sizeof(double), n, fp);
  fwrite(&gamma_s[1], sizeof(double), n, fp);
  fwrite(&gamma_r[1], sizeof(double), n, fp);
  fwrite(&gamma_t[1], sizeof(double), n, fp);
  fwrite(&breakable[1], sizeof(int), n, fp);
  fwrite(&rotmode[1], sizeof(int), n, fp);
  fwrite(&torsion[1], sizeof(int), n, fp);
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::read_restart(FILE *fp)
{
  allocate();
  const int n = atom->nbondtypes;
  if (comm->me == 0) {
    utils::sfread(FLERR, &youngs[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &poisson[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &width[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &eps_crit[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &alpha[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &gamma_n[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &gamma_s[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &gamma_r[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &gamma_t[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &breakable[1], sizeof(int), n, fp, nullptr, error);
    utils::sfread(FLERR, &rotmode[1], sizeof(int), n, fp, nullptr, error);
    utils::sfread(FLERR, &torsion[1], sizeof(int), n, fp, nullptr, error);
  }
  MPI_Bcast(&youngs[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&poisson[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&width[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&eps_crit[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&alpha[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gamma_n[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gamma_s[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gamma_r[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&gamma_t[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&breakable[1], n, MPI_INT, 0, world);
  MPI_Bcast(&rotmode[1], n, MPI_INT, 0, world);
  MPI_Bcast(&torsion[1], n, MPI_INT, 0, world);
  for (int i = 1; i <= n; i++) {
    const double w = width[i];
    const double J = (torsion[i] == TORSION_HIDEM ? 1.0 / 6.0 : SAINT_VENANT_J) * w * w * w * w;
    ea[i] = youngs[i] * w * w;
    ei[i] = youngs[i] * w * w * w * w / 12.0;
    gj[i] = youngs[i] / (2.0 * (1.0 + poisson[i])) * J;
    setflag[i] = 1;
  }
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::write_restart_settings(FILE *fp)
{
  fwrite(&logevery, sizeof(int), 1, fp);
  std::string name = logfile;
  if (!name.empty() && name[0] == '+') name = name.substr(1);
  int len = static_cast<int>(name.size());
  fwrite(&len, sizeof(int), 1, fp);
  if (len) fwrite(name.data(), sizeof(char), len, fp);
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::read_restart_settings(FILE *fp)
{
  int len = 0;
  if (comm->me == 0) {
    utils::sfread(FLERR, &logevery, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &len, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&logevery, 1, MPI_INT, 0, world);
  MPI_Bcast(&len, 1, MPI_INT, 0, world);
  std::string name(len, '\0');
  if (len) {
    if (comm->me == 0) utils::sfread(FLERR, &name[0], sizeof(char), len, fp, nullptr, error);
    MPI_Bcast(&name[0], len, MPI_CHAR, 0, world);
    logfile = "+" + name;    // a restarted run appends to its break log
  }
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->nbondtypes; i++)
    fprintf(fp, "%d %.15g %.15g %.15g %.15g %.15g damp %.15g %.15g %.15g %.15g break %s rotation %s torsion %s\n",
            i, youngs[i], poisson[i], width[i], eps_crit[i], alpha[i], gamma_n[i], gamma_s[i],
            gamma_r[i], gamma_t[i], breakable[i] ? "yes" : "no",
            rotmode[i] == ROT_ANGLE ? "angle" : "maxcomp",
            torsion[i] == TORSION_HIDEM ? "hidem" : "saint-venant");
}

/* ----------------------------------------------------------------------
   for compute bond/local: energy; fforce = axial part of the force over r;
   extras: strain, rotation measure (rad), criterion value (breaks at 1),
   magnitude of the shear force
------------------------------------------------------------------------- */

double BondHidemBeam::single(int type, double /*rsq*/, int i, int j, double &fforce)
{
  fforce = 0.0;
  for (int k = 0; k < single_extra; k++) svector[k] = 0.0;
  if (type <= 0 || !store) return 0.0;

  int owner = i, partner = j;
  int m = find_slot(i, j, type);
  if (m < 0 && j < atom->nlocal) {
    owner = j;
    partner = i;
    m = find_slot(j, i, type);
  }
  if (m < 0) return 0.0;
  const double *s = store->slot(owner, m);
  if (!(s[FixHidemBeamStore::R0] > 0.0) ||
      s[FixHidemBeamStore::PARTNER] != static_cast<double>(atom->tag[partner]))
    return 0.0;

  int ilo = i, ihi = j;
  if (atom->tag[j] < atom->tag[i]) {
    ilo = j;
    ihi = i;
  }
  Eval ev;
  evaluate(type, s, ilo, ihi, ev, 1);
  const double L2 = ev.L * ev.L;
  fforce = dot3(ev.f_hi, ev.r) / L2;
  double fsh[3];
  for (int d = 0; d < 3; d++) fsh[d] = ev.f_hi[d] - fforce * ev.r[d];
  svector[0] = ev.strain;
  svector[1] = ev.dtheta;
  svector[2] = (ev.tension + alpha[type] * ev.dtheta) / (eps_crit[type] * ev.L0);
  svector[3] = std::sqrt(dot3(fsh, fsh));
  return ev.energy;
}

/* ---------------------------------------------------------------------- */

void *BondHidemBeam::extract(const char *str, int &dim)
{
  dim = 1;
  if (strcmp(str, "E") == 0) return (void *) youngs;
  if (strcmp(str, "nu") == 0) return (void *) poisson;
  if (strcmp(str, "w") == 0) return (void *) width;
  if (strcmp(str, "eps_c") == 0) return (void *) eps_crit;
  if (strcmp(str, "alpha") == 0) return (void *) alpha;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

double BondHidemBeam::memory_usage()
{
  double bytes = Bond::memory_usage();
  bytes += static_cast<double>(maxslotmap) * sizeof(int);
  return bytes;
}
