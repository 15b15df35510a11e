/* ----------------------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   bond_style hidem/beam -- where the beam force is computed.

   Notation for one bond, always taken from its lower-tag end "lo" to its
   higher-tag end "hi" so that both ranks of a bond shared across ranks
   compute it identically:
     r = x_hi - x_lo, L = |r|, e = r/L            chord
     a = R(q_atom) a0, b = R(q_atom) b0, c = a x b
                                                  nodal triad of an end: a0, b0
                                                  are the bond frame's chord and
                                                  a perpendicular in the end's
                                                  body frame when it formed, so
                                                  both triads coincide then
   Elastic energy (A = w^2, I = w^4/12, J per `torsion`, G = E/(2(1+nu))):
     U = EA/(2 L0) (L - L0)^2
       + EI/L0 (2 u_lo.u_lo + 2 u_lo.u_hi + 2 u_hi.u_hi),  u = e x a
       + GJ/(2 L0) s^2,                  s = (c_lo.b_hi - b_lo.c_hi)/2
   u is the (sine of the) rotation of an end's material axis off the chord,
   s the (sine of the) relative twist, so for small deformations U is the
   quadratic form of the 12x12 Euler-Bernoulli stiffness matrix (axial EA/L,
   transverse 12EI/L^3, coupling 6EI/L^2, bending 4EI/L and 2EI/L, torsion
   GJ/L). Forces and torques below are the exact gradients of U.

   Layout of the work per step: for every bond-list entry its slot in the
   store, found at every neighbor build (listslot); bonds in blocks of
   BLOCK gathered (their references copied from the store's slots, which
   the bond list visits in memory order, into one array per component,
   bref), evaluated by kernel_t() (branch-free, vectorised; broken entries
   too, their results unused), then fracture, checks and forces scattered.
   The references live once, in the store (no bond-list-ordered copy), as
   one quaternion per end (packed there: three components and which one was
   left out, unpacked a block at a time): a beam end's frame in space is its
   particle's quaternion times it (no rotation matrix per particle either).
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
// default of the settings keyword overshoot (see settings() and the doc page)
static constexpr double OVERSHOOT_DEFAULT = 1.0;
// first value of the bond style's part of a restart file (layout 2: tag,
// settings, coefficients with the tension mode)
static constexpr double RESTART_FORMAT = -2.0;

// body-to-space rotation matrix of a unit quaternion, row-major
static inline void quat_rowmajor(const double *q, double *R)
{
  double c1[3], c2[3], c3[3];
  qcolumns(q, c1, c2, c3);
  R[0] = c1[0], R[1] = c2[0], R[2] = c3[0];
  R[3] = c1[1], R[4] = c2[1], R[5] = c3[1];
  R[6] = c1[2], R[7] = c2[2], R[8] = c3[2];
}

/* ---------------------------------------------------------------------- */

BondHidemBeam::BondHidemBeam(LAMMPS *_lmp) :
    Bond(_lmp), youngs(nullptr), poisson(nullptr), width(nullptr), eps_crit(nullptr),
    alpha(nullptr), gamma_n(nullptr), gamma_s(nullptr), gamma_r(nullptr), gamma_t(nullptr),
    breakable(nullptr), rotmode(nullptr), torsion(nullptr), tensmode(nullptr), ea(nullptr),
    ei(nullptr), gj(nullptr), store(nullptr), listslot(nullptr), maxlist(0), last_nbondlist(-1),
    last_bondlist(nullptr), logevery(100), overshoot(OVERSHOOT_DEFAULT), r0max(0.0)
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
  memory->destroy(listslot);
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
    memory->destroy(tensmode);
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
  memory->create(tensmode, np1, "bond:tensmode");
  memory->create(ea, np1, "bond:ea");
  memory->create(ei, np1, "bond:ei");
  memory->create(gj, np1, "bond:gj");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
  // type 0 (a broken bond the kernel still runs over): no force, no break
  youngs[0] = poisson[0] = width[0] = eps_crit[0] = alpha[0] = 0.0;
  gamma_n[0] = gamma_s[0] = gamma_r[0] = gamma_t[0] = 0.0;
  ea[0] = ei[0] = gj[0] = 0.0;
  breakable[0] = rotmode[0] = torsion[0] = tensmode[0] = 0;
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
   reference state of a new bond from the current configuration: the rest
   length and, for each end, the bond frame's first two axes (the chord e and
   a perpendicular t) expressed in that particle's body frame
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

  // bond frame: e along the chord, t any perpendicular (no singular direction)
  double e[3] = {r[0] / L, r[1] / L, r[2] / L};
  int k = 0;
  if (std::fabs(e[1]) < std::fabs(e[k])) k = 1;
  if (std::fabs(e[2]) < std::fabs(e[k])) k = 2;
  double t[3] = {-e[k] * e[0], -e[k] * e[1], -e[k] * e[2]};
  t[k] += 1.0;
  const double nt = 1.0 / std::sqrt(dot3(t, t));
  t[0] *= nt;
  t[1] *= nt;
  t[2] *= nt;

  const int ends[2] = {ilo, ihi};
  for (int end = 0; end < 2; end++) {
    double q[4] = {quat[ends[end]][0], quat[ends[end]][1], quat[ends[end]][2], quat[ends[end]][3]};
    qnormalize(q);
    double R[9], abody[3], bbody[3], cbody[3];
    quat_rowmajor(q, R);
    // body = R^T space; the frame as the quaternion of its rotation
    for (int d = 0; d < 3; d++) {
      abody[d] = R[d] * e[0] + R[3 + d] * e[1] + R[6 + d] * e[2];
      bbody[d] = R[d] * t[0] + R[3 + d] * t[1] + R[6 + d] * t[2];
    }
    cross3(abody, bbody, cbody);
    qfromcolumns(abody, bbody, cbody, &s[end ? FixHidemBeamStore::QHI : FixHidemBeamStore::QLO]);
  }
  s[FixHidemBeamStore::R0] = L;
  if (L > r0max) r0max = L;
  const double diameter =
      atom->radius[ilo] + atom->radius[ihi];    // the two radii: a mean diameter
  if (diameter > 0.0) store->note_close_bond(L / diameter);
}

/* ----------------------------------------------------------------------
   the beam for nb bonds at once, written for the vectoriser: no branches,
   no calls, every output per bond in its own array. For bond k, ends lo[k]
   and hi[k] index xb/vb/wb (stride 3) and qb (stride 4, the particles'
   body-to-space quaternions); its reference is list entry base + k
   (component c at slotbase[c * slotstride + base + k]), tp[k] its type.
------------------------------------------------------------------------- */

void BondHidemBeam::kernel(int nb, int base, const double *HIDEM_RESTRICT xb,
                           const double *HIDEM_RESTRICT vb, const double *HIDEM_RESTRICT wb,
                           const double *HIDEM_RESTRICT qb, int damping)
{
  // one bond type in the block (the usual case): its parameters are loop
  // constants instead of a gather per bond
  int uniform = 1;
  for (int k = 1; k < nb; k++) uniform &= (btype[k] == btype[0]);
  if (damping) {
    if (uniform)
      kernel_t<1, 1>(nb, base, xb, vb, wb, qb);
    else
      kernel_t<1, 0>(nb, base, xb, vb, wb, qb);
  } else {
    if (uniform)
      kernel_t<0, 1>(nb, base, xb, vb, wb, qb);
    else
      kernel_t<0, 0>(nb, base, xb, vb, wb, qb);
  }
}

template <int DAMPING, int UNIFORM>
void BondHidemBeam::kernel_t(int nb, int base, const double *HIDEM_RESTRICT xb,
                             const double *HIDEM_RESTRICT vb, const double *HIDEM_RESTRICT wb,
                             const double *HIDEM_RESTRICT qb)
{
  const int *lo = blo, *hi = bhi, *tp = btype;
  // reference component c of bond k at sb[c * st + base + k]: unit-stride loads
  const double *HIDEM_RESTRICT sb = slotbase;
  const int st = slotstride;
  Block &o = out;
  const double *ea_ = ea, *ei_ = ei, *gj_ = gj;
  const double *gn_ = gamma_n, *gs_ = gamma_s, *gr_ = gamma_r, *gt_ = gamma_t;
  const double *al_ = alpha, *ec_ = eps_crit;
  const int *brk_ = breakable;
  const int t0 = (nb > 0) ? tp[0] : 0;

#if defined(_OPENMP) || defined(HIDEM_OMP_SIMD)
#pragma omp simd
#endif
  for (int k = 0; k < nb; k++) {
    const int i = lo[k], j = hi[k], t = UNIFORM ? t0 : tp[k];
    const int so_k = base + k;    // explicit indices (not derived pointers) let GCC vectorise
    const double rx = xb[3 * j] - xb[3 * i];
    const double ry = xb[3 * j + 1] - xb[3 * i + 1];
    const double rz = xb[3 * j + 2] - xb[3 * i + 2];
    const double L = std::sqrt(rx * rx + ry * ry + rz * rz);
    const double rinv = 1.0 / L;
    const double ex = rx * rinv, ey = ry * rinv, ez = rz * rinv;
    const double L0 = sb[LR0 * st + so_k];
    const double L0inv = 1.0 / L0;
    const double ka = ea_[t] * L0inv, kb = ei_[t] * L0inv, kt = gj_[t] * L0inv;

    // nodal triads (a = material bond axis, b, c = a x b) of both ends: the
    // particle's quaternion times the end's reference quaternion
    double alx, aly, alz, blx, bly, blz, clx, cly, clz;
    double ahx, ahy, ahz, bhx, bhy, bhz, chx, chy, chz;
    qtriad(qb[4 * i], qb[4 * i + 1], qb[4 * i + 2], qb[4 * i + 3], sb[LQLO * st + so_k],
           sb[(LQLO + 1) * st + so_k], sb[(LQLO + 2) * st + so_k], sb[(LQLO + 3) * st + so_k], alx,
           aly, alz, blx, bly, blz, clx, cly, clz);
    qtriad(qb[4 * j], qb[4 * j + 1], qb[4 * j + 2], qb[4 * j + 3], sb[LQHI * st + so_k],
           sb[(LQHI + 1) * st + so_k], sb[(LQHI + 2) * st + so_k], sb[(LQHI + 3) * st + so_k], ahx,
           ahy, ahz, bhx, bhy, bhz, chx, chy, chz);

    // axial
    const double dL = L - L0;
    const double fax = ka * dL;
    double en = 0.5 * ka * dL * dL;

    // bending: u = e x a, g = dU/du, torque -a x (g x e) = -(g (a.e) - e (a.g))
    const double ulx = ey * alz - ez * aly, uly = ez * alx - ex * alz, ulz = ex * aly - ey * alx;
    const double uhx = ey * ahz - ez * ahy, uhy = ez * ahx - ex * ahz, uhz = ex * ahy - ey * ahx;
    const double glx = kb * (4.0 * ulx + 2.0 * uhx), gly = kb * (4.0 * uly + 2.0 * uhy),
                 glz = kb * (4.0 * ulz + 2.0 * uhz);
    const double ghx = kb * (2.0 * ulx + 4.0 * uhx), ghy = kb * (2.0 * uly + 4.0 * uhy),
                 ghz = kb * (2.0 * ulz + 4.0 * uhz);
    en += 2.0 * kb *
        (ulx * ulx + uly * uly + ulz * ulz + ulx * uhx + uly * uhy + ulz * uhz + uhx * uhx +
         uhy * uhy + uhz * uhz);
    const double ael = alx * ex + aly * ey + alz * ez, agl = alx * glx + aly * gly + alz * glz;
    const double aeh = ahx * ex + ahy * ey + ahz * ez, agh = ahx * ghx + ahy * ghy + ahz * ghz;
    double tlx = -(glx * ael - ex * agl), tly = -(gly * ael - ey * agl),
           tlz = -(glz * ael - ez * agl);
    double thx = -(ghx * aeh - ex * agh), thy = -(ghy * aeh - ey * agh),
           thz = -(ghz * aeh - ez * agh);
    // chord force from bending: -(I - e e^T)(a_lo x g_lo + a_hi x g_hi)/L on hi
    const double hx = (aly * glz - alz * gly) + (ahy * ghz - ahz * ghy);
    const double hy = (alz * glx - alx * glz) + (ahz * ghx - ahx * ghz);
    const double hz = (alx * gly - aly * glx) + (ahx * ghy - ahy * ghx);
    const double he = hx * ex + hy * ey + hz * ez;
    double fhx = -fax * ex - (hx - he * ex) * rinv;
    double fhy = -fax * ey - (hy - he * ey) * rinv;
    double fhz = -fax * ez - (hz - he * ez) * rinv;

    // relative rotation N_lo^T N_hi: sin(theta) n from its skew part, cos from the trace
    const double m32 = clx * bhx + cly * bhy + clz * bhz, m23 = blx * chx + bly * chy + blz * chz;
    const double m13 = alx * chx + aly * chy + alz * chz, m31 = clx * ahx + cly * ahy + clz * ahz;
    const double m21 = blx * ahx + bly * ahy + blz * ahz, m12 = alx * bhx + aly * bhy + alz * bhz;
    const double tr = alx * ahx + aly * ahy + alz * ahz + blx * bhx + bly * bhy + blz * bhz +
        clx * chx + cly * chy + clz * chz;
    const double s1 = 0.5 * (m32 - m23), s2 = 0.5 * (m13 - m31), s3 = 0.5 * (m21 - m12);
    const double sn = std::sqrt(s1 * s1 + s2 * s2 + s3 * s3);
    const double cs = 0.5 * (tr - 1.0);
    const double x2 = sn * sn;
    // asin series, used while cos(theta) > 0.99 (theta < 8.1 deg): error < 1e-12 rad
    const double ths = sn *
        (1.0 +
         x2 *
             (1.0 / 6.0 +
              x2 *
                  (3.0 / 40.0 +
                   x2 *
                       (5.0 / 112.0 +
                        x2 *
                            (35.0 / 1152.0 +
                             x2 *
                                 (63.0 / 2816.0 +
                                  x2 * (231.0 / 13312.0 + x2 * (143.0 / 10240.0))))))));

    // twist: s = (c_lo.b_hi - b_lo.c_hi)/2 = s1, ds = (dw_lo - dw_hi).tw
    const double ct = kt * s1;
    en += 0.5 * kt * s1 * s1;
    const double twx = 0.5 * ((cly * bhz - clz * bhy) - (bly * chz - blz * chy));
    const double twy = 0.5 * ((clz * bhx - clx * bhz) - (blz * chx - blx * chz));
    const double twz = 0.5 * ((clx * bhy - cly * bhx) - (blx * chy - bly * chx));
    tlx -= ct * twx;
    tly -= ct * twy;
    tlz -= ct * twz;
    thx += ct * twx;
    thy += ct * twy;
    thz += ct * twz;

    if (DAMPING) {
      // normal, shear (rigid rotation removed), rolling and twisting damping;
      // each conserves linear and angular momentum and only dissipates
      const double gn = gn_[t], gs = gs_[t], gr = gr_[t], gt = gt_[t];
      const double vx = vb[3 * j] - vb[3 * i], vy = vb[3 * j + 1] - vb[3 * i + 1],
                   vz = vb[3 * j + 2] - vb[3 * i + 2];
      const double wax = 0.5 * (wb[3 * j] + wb[3 * i]), way = 0.5 * (wb[3 * j + 1] + wb[3 * i + 1]),
                   waz = 0.5 * (wb[3 * j + 2] + wb[3 * i + 2]);
      const double wrx = wb[3 * j] - wb[3 * i], wry = wb[3 * j + 1] - wb[3 * i + 1],
                   wrz = wb[3 * j + 2] - wb[3 * i + 2];
      const double vn = vx * ex + vy * ey + vz * ez;
      const double vtx = vx - vn * ex - (way * rz - waz * ry);
      const double vty = vy - vn * ey - (waz * rx - wax * rz);
      const double vtz = vz - vn * ez - (wax * ry - way * rx);
      const double fsx = -gs * vtx, fsy = -gs * vty, fsz = -gs * vtz;
      const double rfx = ry * fsz - rz * fsy, rfy = rz * fsx - rx * fsz, rfz = rx * fsy - ry * fsx;
      const double wt = wrx * ex + wry * ey + wrz * ez;
      const double trx = gr * (wrx - wt * ex) + gt * wt * ex;
      const double try_ = gr * (wry - wt * ey) + gt * wt * ey;
      const double trz = gr * (wrz - wt * ez) + gt * wt * ez;
      fhx += -gn * vn * ex + fsx;
      fhy += -gn * vn * ey + fsy;
      fhz += -gn * vn * ez + fsz;
      tlx += -0.5 * rfx + trx;
      tly += -0.5 * rfy + try_;
      tlz += -0.5 * rfz + trz;
      thx += -0.5 * rfx - trx;
      thy += -0.5 * rfy - try_;
      thz += -0.5 * rfz - trz;
    }

    o.fh[0][k] = fhx;
    o.fh[1][k] = fhy;
    o.fh[2][k] = fhz;
    o.tl[0][k] = tlx;
    o.tl[1][k] = tly;
    o.tl[2][k] = tlz;
    o.th[0][k] = thx;
    o.th[1][k] = thy;
    o.th[2][k] = thz;
    o.r[0][k] = rx;
    o.r[1][k] = ry;
    o.r[2][k] = rz;
    o.en[k] = en;
    o.dl[k] = dL;
    o.l0[k] = L0;
    o.sn[k] = sn;
    o.cs[k] = cs;
    o.ths[k] = ths;
    o.s1[k] = s1;
    o.s2[k] = s2;
    o.s3[k] = s3;
    // 1 if the bond may break (criterion crossed on the series angle, or an
    // angle too large for the series): the scatter loop then decides exactly.
    // The tension term is clipped at 0 here whatever the type's `tension`
    // mode: the signed term dL is never larger, so this flags every bond that
    // can break under either rule (a superset, no per-type branch)
    const double crit = (dL > 0.0 ? dL : 0.0) + al_[t] * ths - ec_[t] * L0;
    const int brk = (brk_[t] != 0) & ((crit > 0.0) | (cs <= 0.99));
    o.brk[k] = brk;
    // any NaN or Inf in the bond's output makes chk non-finite (chk - chk is
    // then NaN, never 0); a beam stretched to 3x or squeezed to 1/3 of its
    // rest length is not ice any more. Either sends the bond to the scatter's
    // checks, which name it: the common bond takes no branch there
    const double chk = fhx + fhy + fhz + tlx + tly + tlz + thx + thy + thz + en;
    o.chk[k] = chk;
    const int bad = !(chk - chk == 0.0) | (L > 3.0 * L0) | (3.0 * L < L0);
    o.att[k] = brk | bad;
  }
}

/* ----------------------------------------------------------------------
   rotation measure of bond k of the last kernel call (rad)
------------------------------------------------------------------------- */

double BondHidemBeam::block_dtheta(int k, int base, int type, const double *qb)
{
  const double theta = (out.cs[k] > 0.99) ? out.ths[k] : std::atan2(out.sn[k], out.cs[k]);
  if (rotmode[type] == ROT_ANGLE) return theta;
  // HiDEM: the largest space-frame component of the relative rotation vector
  // theta n, with n in the lo end's nodal frame turned into space by N_lo
  const double sc = (out.sn[k] > 0.0) ? theta / out.sn[k] : 1.0;
  const double v1 = sc * out.s1[k], v2 = sc * out.s2[k], v3 = sc * out.s3[k];
  const double *q = qb + 4 * blo[k];
  double r[4];
  for (int c = 0; c < 4; c++) r[c] = slotbase[(LQLO + c) * slotstride + base + k];
  double a[3], b[3], c[3];
  qtriad(q[0], q[1], q[2], q[3], r[0], r[1], r[2], r[3], a[0], a[1], a[2], b[0], b[1], b[2], c[0],
         c[1], c[2]);
  double m = 0.0;
  for (int d = 0; d < 3; d++) m = std::fmax(m, std::fabs(v1 * a[d] + v2 * b[d] + v3 * c[d]));
  return m;
}

/* ----------------------------------------------------------------------
   the rise of the fracture criterion of bond k of the last kernel call in
   the step just made (length units): dt (|e.(v_hi - v_lo)| + alpha
   |omega_hi - omega_lo|). Velocity Verlet moved the particles and turned
   them with these (half-step) velocities, so this bounds the change of
   dL + alpha |dtheta| since the last step, to first order in dt
------------------------------------------------------------------------- */

double BondHidemBeam::step_rise(int k, int type) const
{
  double **v = atom->v;
  double **omega = atom->omega;
  const int i = blo[k], j = bhi[k];
  const double r[3] = {out.r[0][k], out.r[1][k], out.r[2][k]};
  const double dv[3] = {v[j][0] - v[i][0], v[j][1] - v[i][1], v[j][2] - v[i][2]};
  const double dw[3] = {omega[j][0] - omega[i][0], omega[j][1] - omega[i][1],
                        omega[j][2] - omega[i][2]};
  const double L = std::sqrt(dot3(r, r));
  const double rate = std::fabs(dot3(dv, r)) / L + alpha[type] * std::sqrt(dot3(dw, dw));
  return update->dt * rate;
}

/* ----------------------------------------------------------------------
   velocity Verlet's stability bound 2/omega_max (time units) of the lighter
   end of a beam of this type and rest length, held by 12 such beams
   (Gershgorin row sums, undamped; the same bound as pyhidem.timestep), 0 if
   per-atom masses are unknown
------------------------------------------------------------------------- */

double BondHidemBeam::verlet_bound(int type, double L0, int i, int j) const
{
  if (!atom->rmass_flag || !atom->radius_flag) return 0.0;
  const int lighter = (atom->rmass[j] < atom->rmass[i]) ? j : i;
  const double m = atom->rmass[lighter], rad = atom->radius[lighter];
  if (!(m > 0.0) || !(rad > 0.0) || !(L0 > 0.0)) return 0.0;
  const double inertia = 0.4 * m * rad * rad;
  const double ka = ea[type] / L0, kb = ei[type] / L0, kt = gj[type] / L0;
  const double k12 = 12.0 * ei[type] / (L0 * L0 * L0), k6 = 6.0 * ei[type] / (L0 * L0);
  const double cross = k6 / std::sqrt(m * inertia);
  double row = 2.0 * ka / m;
  row = std::fmax(row, 2.0 * k12 / m + 2.0 * cross);
  row = std::fmax(row, 6.0 * kb / inertia + 2.0 * cross);
  row = std::fmax(row, 2.0 * kt / inertia);
  return 2.0 / std::sqrt(12.0 * row);
}

/* ----------------------------------------------------------------------
   the store slot of bondlist entry n (its owner's bond slot), giving the
   slot a reference if it has none
------------------------------------------------------------------------- */

void BondHidemBeam::fill_list_entry(int n)
{
  int **bondlist = neighbor->bondlist;
  tagint *tag = atom->tag;

  const int type = bondlist[n][2];
  const int i1 = bondlist[n][0];
  const int i2 = bondlist[n][1];
  listslot[n] = NOSLOT;
  if (type <= 0) return;    // not evaluated (the kernel runs over it on a unit reference)

  const int m = find_slot(i1, i2, type);
  if (m < 0)
    error->one(FLERR, "Bond hidem/beam: bond {}-{} of type {} is not in the bond list of atom {}",
               tag[i1], tag[i2], type, tag[i1]);
  if (!store->formed(i1, m, tag[i2])) {
    int ilo = i1, ihi = i2;
    if (tag[i2] < tag[i1]) {
      ilo = i2;
      ihi = i1;
    }
    double s[FixHidemBeamStore::NDATA];
    init_reference(s, ilo, ihi);
    s[FixHidemBeamStore::PARTNER] = static_cast<double>(tag[i2]);
    store->put_slot(i1, m, s);
    // newton_bond off keeps a copy of the bond on each end; when both ends
    // are here, only i1's is in the bond list: give the other one the same
    // reference now, before the atoms may part to different ranks
    if (!force->newton_bond && i2 < atom->nlocal) {
      const int m2 = find_slot(i2, i1, type);
      if (m2 >= 0) {
        s[FixHidemBeamStore::PARTNER] = static_cast<double>(tag[i1]);
        store->put_slot(i2, m2, s);
      }
    }
  }
  listslot[n] = static_cast<unsigned char>(m);
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  if (!store) error->all(FLERR, "Bond hidem/beam: no reference store, init_style was not called");

  double **x = atom->x;
  double **f = atom->f;
  double **torque = atom->torque;
  double **quat = atom->quat;
  tagint *tag = atom->tag;
  int **bond_type = atom->bond_type;
  const int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;
  const int can_break = (update->setupflag == 0);

  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;

  // reference data in bondlist order, one array per component (streamed by
  // the kernel), refreshed whenever LAMMPS rebuilds the bond list
  if (nbondlist > maxlist) {
    maxlist = nbondlist + nbondlist / 16 + 16;
    memory->destroy(listslot);
    memory->create(listslot, maxlist, "hidem/beam:listslot");
    last_nbondlist = -1;
  }
  // (neighbor->ago is 0 in the step of a neighbor build, setups included; the
  // per-entry check in the gather below catches any other change of the list)
  if (neighbor->ago == 0 || nbondlist != last_nbondlist || bondlist != last_bondlist) {
    for (int n = 0; n < nbondlist; n++) fill_list_entry(n);
    last_nbondlist = nbondlist;
    last_bondlist = bondlist;
  }

  int damping = 0;
  for (int t = 1; t <= atom->nbondtypes; t++)
    if (setflag[t] &&
        (gamma_n[t] != 0.0 || gamma_s[t] != 0.0 || gamma_r[t] != 0.0 || gamma_t[t] != 0.0))
      damping = 1;
  slotbase = &bref[0][0];
  slotstride = BLOCK;
  tagint **bond_atom = atom->bond_atom;
  int *num_bond = atom->num_bond;
  const double *xb = x[0];
  const double *vb = damping ? atom->v[0] : xb;
  const double *wb = damping ? atom->omega[0] : xb;
  const double *qbase = quat[0];
  // per-atom tallies go through ev_tally_xyz, the global ones are summed here
  const int peratom = eflag_atom || vflag_atom;
  double esum = 0.0, vsum[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};

  for (int n0 = 0; n0 < nbondlist; n0 += BLOCK) {
    const int n1 = (n0 + BLOCK < nbondlist) ? n0 + BLOCK : nbondlist;

    // gather: check that the slot of list entry n still holds bond n (other
    // commands may rebuild the bond list between neighbor builds), lo/hi by
    // tag, the references into the block. The kernel runs over every entry,
    // broken ones included (their results are not used)
    const int nb = n1 - n0;
    for (int k = 0; k < nb; k++) {
      const int n = n0 + k;
      const int type = bondlist[n][2];
      const int i1 = bondlist[n][0];
      const int i2 = bondlist[n][1];
      int m = (listslot[n] == NOSLOT) ? -1 : listslot[n];
      if (type > 0 &&
          (m < 0 || m >= num_bond[i1] || bond_atom[i1][m] != tag[i2] || bond_type[i1][m] != type)) {
        fill_list_entry(n);
        m = (listslot[n] == NOSLOT) ? -1 : listslot[n];
      }
      if (type > 0) {
        store->read_packed(i1, m, bref[LR0][k], &bref[LQLO][k], &bref[LQHI][k], BLOCK, bdrop[0][k],
                           bdrop[1][k]);
      } else {    // the unit reference
        bref[LR0][k] = 1.0;
        for (int c = 0; c < 3; c++) bref[LQLO + c][k] = bref[LQHI + c][k] = 0.0;
        bdrop[0][k] = bdrop[1][k] = 0.0;
      }
      int ilo = i1, ihi = i2;
      if (tag[i2] < tag[i1]) {
        ilo = i2;
        ihi = i1;
      }
      blo[k] = ilo;
      bhi[k] = ihi;
      // a broken entry takes the type of the entry before it (one type per
      // block stays one), or 0, whose parameters are all zero
      btype[k] = (type > 0) ? type : (k > 0 ? btype[k - 1] : 0);
    }

    FixHidemBeamStore::unpack_block(&bref[LQLO][0], bdrop[0], nb, BLOCK);
    FixHidemBeamStore::unpack_block(&bref[LQHI][0], bdrop[1], nb, BLOCK);
    kernel(nb, 0, xb, vb, wb, qbase, damping);

    // scatter: forces and tallies; fracture and checks only for the bonds
    // the kernel sent there (att)
    for (int k = 0; k < nb; k++) {
      const int n = n0 + k;
      const int type = bondlist[n][2];
      if (type <= 0) continue;
      if (out.att[k] && attend(k, n, type, can_break, qbase)) continue;    // it broke
      const int ilo = blo[k], ihi = bhi[k];
      const double fx = out.fh[0][k], fy = out.fh[1][k], fz = out.fh[2][k];
      if (newton_bond || ilo < nlocal) {
        f[ilo][0] -= fx;
        f[ilo][1] -= fy;
        f[ilo][2] -= fz;
        torque[ilo][0] += out.tl[0][k];
        torque[ilo][1] += out.tl[1][k];
        torque[ilo][2] += out.tl[2][k];
      }
      if (newton_bond || ihi < nlocal) {
        f[ihi][0] += fx;
        f[ihi][1] += fy;
        f[ihi][2] += fz;
        torque[ihi][0] += out.th[0][k];
        torque[ihi][1] += out.th[1][k];
        torque[ihi][2] += out.th[2][k];
      }
      if (!evflag) continue;
      const double rx = out.r[0][k], ry = out.r[1][k], rz = out.r[2][k];
      if (peratom) {
        // force on i1 and del = x_i1 - x_i2, as ev_tally_xyz expects
        const int i1 = bondlist[n][0], i2 = bondlist[n][1];
        const double sgn = (i1 == ilo) ? -1.0 : 1.0;
        ev_tally_xyz(i1, i2, nlocal, newton_bond, out.en[k], sgn * fx, sgn * fy, sgn * fz, sgn * rx,
                     sgn * ry, sgn * rz);
      } else {
        // the global sums ev_tally_xyz would make (the signs cancel in the
        // virial), kept here: one call per beam was 2 % of the step
        const double w =
            newton_bond ? 1.0 : 0.5 * ((ilo < nlocal ? 1.0 : 0.0) + (ihi < nlocal ? 1.0 : 0.0));
        esum += w * out.en[k];
        vsum[0] += w * rx * fx;
        vsum[1] += w * ry * fy;
        vsum[2] += w * rz * fz;
        vsum[3] += w * rx * fy;
        vsum[4] += w * rx * fz;
        vsum[5] += w * ry * fz;
      }
    }
  }
  if (eflag_global) energy += esum;
  if (vflag_global)
    for (int c = 0; c < 6; c++) virial[c] += vsum[c];
}

/* ----------------------------------------------------------------------
   the slow path of bond k of the block (bond-list entry n) that the kernel
   flagged: its fracture (in the step it happens: dL + alpha |dtheta| >
   eps_c L0, the tension signed, or max(dL, 0) with tension positive) and
   its checks (unstable length, non-finite force: an error naming it).
   Returns 1 if it broke (its entry and slots are type 0 from now on)
------------------------------------------------------------------------- */

int BondHidemBeam::attend(int k, int n, int type, int can_break, const double *qbase)
{
  int **bondlist = neighbor->bondlist;
  int **bond_type = atom->bond_type;
  tagint *tag = atom->tag;
  double **x = atom->x;
  const int nlocal = atom->nlocal;
  const int ilo = blo[k], ihi = bhi[k];
  const int i1 = bondlist[n][0], i2 = bondlist[n][1];
  const double L0 = out.l0[k];

  if (can_break && out.brk[k]) {
    const double dtheta = block_dtheta(k, 0, type, qbase);
    const double tension = (tensmode[type] == TENSION_POSITIVE && out.dl[k] < 0.0) ? 0.0
                                                                                   : out.dl[k];
    const double limit = eps_crit[type] * L0;
    const double rot_term = alpha[type] * dtheta;
    if (tension + rot_term > limit) {
      bondlist[n][2] = 0;
      const int m1 = find_slot(i1, i2, type);    // rare: look the slot up afresh
      if (m1 >= 0) bond_type[i1][m1] = 0;
      if (i2 < nlocal) {
        const int m2 = find_slot(i2, i1, type);
        if (m2 >= 0) bond_type[i2][m2] = 0;
      }
      // count once: the owner with newton_bond on, the lower tag without
      if (force->newton_bond || i2 < nlocal || tag[i1] < tag[i2]) {
        const double rec[FixHidemBeamStore::NRECORD] = {static_cast<double>(update->ntimestep),
                                                        static_cast<double>(tag[ilo]),
                                                        static_cast<double>(tag[ihi]),
                                                        x[ilo][0] + 0.5 * out.r[0][k],
                                                        x[ilo][1] + 0.5 * out.r[1][k],
                                                        x[ilo][2] + 0.5 * out.r[2][k],
                                                        out.dl[k] / L0,
                                                        dtheta,
                                                        tension / limit,
                                                        rot_term / limit,
                                                        static_cast<double>(type)};
        store->record_break(rec, tension >= rot_term);
        store->note_break(tag[ilo], tag[ihi]);
        // how far the criterion rose in this one step: the time-step check
        const double info[FixHidemBeamStore::NRISE - 1] = {
            static_cast<double>(tag[ilo]), static_cast<double>(tag[ihi]), static_cast<double>(type),
            (tension + rot_term) / limit, verlet_bound(type, L0, ilo, ihi)};
        store->note_rise(step_rise(k, type) / limit, info);
      }
      return 1;
    }
  }

  // an intact beam stretched to 3x or squeezed to 1/3 of its rest length
  // is not ice any more: the integration has gone unstable
  const double L = L0 + out.dl[k];
  if (L > 3.0 * L0 || L < L0 / 3.0)
    error->one(FLERR,
               "Bond hidem/beam: bond {}-{} (type {}) at {} of its rest length {} at step {}: "
               "the run is unstable (time step too large for the stiffness, or overlapping "
               "particles)",
               tag[ilo], tag[ihi], type, L / L0, L0, update->ntimestep);
  if (!std::isfinite(out.chk[k]))
    error->one(FLERR,
               "Bond hidem/beam: non-finite force on bond {}-{} (type {}) at step {}: "
               "length {} m, rest length {}; the time step is likely too large",
               tag[ilo], tag[ihi], type, update->ntimestep, L0 + out.dl[k], L0);
  return 0;
}

/* ----------------------------------------------------------------------
   bond_style hidem/beam [log FILE | log/append FILE] [log/every N]
                         [overshoot X|off]
------------------------------------------------------------------------- */

void BondHidemBeam::settings(int narg, char **arg)
{
  int iarg = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "log") == 0 || strcmp(arg[iarg], "log/append") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Bond style hidem/beam: keyword {} needs a file name", arg[iarg]);
      logfile = arg[iarg + 1];
      if (strcmp(arg[iarg], "log/append") == 0) logfile = "+" + logfile;
      iarg += 2;
    } else if (strcmp(arg[iarg], "log/every") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Bond style hidem/beam: keyword log/every needs a value");
      logevery = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (logevery < 1)
        error->all(FLERR, "Bond style hidem/beam: log/every must be >= 1, got {}", logevery);
      iarg += 2;
    } else if (strcmp(arg[iarg], "overshoot") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Bond style hidem/beam: keyword overshoot needs a value or off");
      if (strcmp(arg[iarg + 1], "off") == 0) {
        overshoot = 0.0;
      } else {
        overshoot = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
        if (!(overshoot > 0.0))
          error->all(FLERR, "Bond style hidem/beam: overshoot must be > 0 or off, got {}",
                     arg[iarg + 1]);
      }
      iarg += 2;
    } else {
      error->all(FLERR,
                 "Bond style hidem/beam: unknown keyword {} (expected log, log/append, log/every, "
                 "overshoot)",
                 arg[iarg]);
    }
  }
  // with the box made, the store exists from here on: read_data ... fix
  // hidem_beam needs it before the data file's atoms come in
  if (domain->box_exist && atom->molecular) make_store();
}

/* ----------------------------------------------------------------------
   bond_coeff type E nu w eps_c alpha [damp gn gs gr gt] [break yes|no]
              [rotation angle|maxcomp] [torsion hidem|saint-venant]
              [tension signed|positive]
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
  if (!(ec > 0.0))
    error->all(FLERR, "Bond hidem/beam: critical strain eps_c must be > 0, got {}", ec);
  if (!(al >= 0.0))
    error->all(FLERR, "Bond hidem/beam: rotation coefficient alpha must be >= 0, got {}", al);

  double gn = 0.0, gs = 0.0, gr = 0.0, gt = 0.0;
  int brk = 1, rot = ROT_ANGLE, tor = TORSION_HIDEM, ten = TENSION_SIGNED;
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
        error->all(FLERR, "Bond hidem/beam: damp coefficients must be >= 0, got {} {} {} {}", gn,
                   gs, gr, gt);
      iarg += 5;
    } else if (strcmp(arg[iarg], "break") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Bond hidem/beam: keyword break needs yes or no");
      brk = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "rotation") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Bond hidem/beam: keyword rotation needs angle or maxcomp");
      if (strcmp(arg[iarg + 1], "angle") == 0)
        rot = ROT_ANGLE;
      else if (strcmp(arg[iarg + 1], "maxcomp") == 0)
        rot = ROT_MAXCOMP;
      else
        error->all(FLERR, "Bond hidem/beam: rotation must be angle or maxcomp, got {}",
                   arg[iarg + 1]);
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
    } else if (strcmp(arg[iarg], "tension") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Bond hidem/beam: keyword tension needs signed or positive");
      if (strcmp(arg[iarg + 1], "signed") == 0)
        ten = TENSION_SIGNED;
      else if (strcmp(arg[iarg + 1], "positive") == 0)
        ten = TENSION_POSITIVE;
      else
        error->all(FLERR, "Bond hidem/beam: tension must be signed or positive, got {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR,
                 "Bond hidem/beam: unknown bond_coeff keyword {} (expected damp, break, rotation, "
                 "torsion, tension)",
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
    tensmode[i] = ten;
    ea[i] = E * A;
    ei[i] = E * I;
    gj[i] = G * J;
    setflag[i] = 1;
    count++;
  }
  if (count == 0)
    error->all(FLERR, "Incorrect args for bond coefficients: no bond type in {}", arg[0]);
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
  if (atom->bond_per_atom >= NOSLOT)
    error->all(FLERR,
               "Bond hidem/beam: {} bond slots per atom (bonds per atom with extra/bond/per/atom); "
               "at most {}",
               atom->bond_per_atom, NOSLOT - 1);

  make_store();
  store->open_log(logfile, logevery);
  store->set_overshoot(overshoot);
}

/* ----------------------------------------------------------------------
   the internal fix "hidem_beam" that holds the per-bond reference state;
   made by bond_style or the first bond_coeff once the box exists (so thermo
   can name f_hidem_beam and read_data can give it its section) or, after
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
  // rest lengths are per bond: the longest seen so far on this rank. LAMMPS
  // wants ghosts out to 1.5x this value; a beam breaks long before stretching
  // that far, so give the length a breakable beam can reach, over 1.5
  double stretch = 1.0;
  int any_unbreakable = 0;
  for (int t = 1; t <= atom->nbondtypes; t++) {
    if (!allocated || !setflag[t]) continue;
    if (breakable[t])
      stretch = std::fmax(stretch, 1.0 + eps_crit[t]);
    else
      any_unbreakable = 1;
  }
  if (any_unbreakable) stretch = 1.5;
  return r0max * stretch / 1.5;
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::write_restart(FILE *fp)
{
  // LAMMPS calls only write_restart()/read_restart(): the settings go first
  // (as upstream styles do), after a format tag that an older file, whose
  // first value is a Young's modulus (> 0), cannot have
  const double format = RESTART_FORMAT;
  fwrite(&format, sizeof(double), 1, fp);
  write_restart_settings(fp);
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
  fwrite(&tensmode[1], sizeof(int), n, fp);
}

/* ---------------------------------------------------------------------- */

void BondHidemBeam::read_restart(FILE *fp)
{
  allocate();
  const int n = atom->nbondtypes;
  double format = 0.0;
  if (comm->me == 0) utils::sfread(FLERR, &format, sizeof(double), 1, fp, nullptr, error);
  MPI_Bcast(&format, 1, MPI_DOUBLE, 0, world);
  // a file of the older layout starts with the first type's E (no tag, no
  // settings, no tension mode: those runs clipped the tension term)
  const int legacy = (format != RESTART_FORMAT);
  if (legacy && !(format > 0.0))
    error->all(FLERR, "Bond hidem/beam: restart file has an unknown layout (tag {})", format);
  if (!legacy) read_restart_settings(fp);
  if (comm->me == 0) {
    if (legacy) {
      youngs[1] = format;
      if (n > 1) utils::sfread(FLERR, &youngs[2], sizeof(double), n - 1, fp, nullptr, error);
    } else {
      utils::sfread(FLERR, &youngs[1], sizeof(double), n, fp, nullptr, error);
    }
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
    if (legacy)
      for (int i = 1; i <= n; i++) tensmode[i] = TENSION_POSITIVE;
    else
      utils::sfread(FLERR, &tensmode[1], sizeof(int), n, fp, nullptr, error);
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
  MPI_Bcast(&tensmode[1], n, MPI_INT, 0, world);
  if (legacy && comm->me == 0)
    error->warning(FLERR,
                   "Bond hidem/beam: restart file of an older plugin version: tension positive "
                   "(its fracture rule) for every bond type, log settings not restored");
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
  fwrite(&overshoot, sizeof(double), 1, fp);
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
    utils::sfread(FLERR, &overshoot, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &len, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&logevery, 1, MPI_INT, 0, world);
  MPI_Bcast(&overshoot, 1, MPI_DOUBLE, 0, world);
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
    fprintf(fp,
            "%d %.15g %.15g %.15g %.15g %.15g damp %.15g %.15g %.15g %.15g break %s rotation %s "
            "torsion %s tension %s\n",
            i, youngs[i], poisson[i], width[i], eps_crit[i], alpha[i], gamma_n[i], gamma_s[i],
            gamma_r[i], gamma_t[i], breakable[i] ? "yes" : "no",
            rotmode[i] == ROT_ANGLE ? "angle" : "maxcomp",
            torsion[i] == TORSION_HIDEM ? "hidem" : "saint-venant",
            tensmode[i] == TENSION_SIGNED ? "signed" : "positive");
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
  if (!store->formed(owner, m, atom->tag[partner])) return 0.0;

  int ilo = i, ihi = j;
  if (atom->tag[j] < atom->tag[i]) {
    ilo = j;
    ihi = i;
  }
  // the kernel on a block of one bond, on copies of the two particles
  double xb[6], zero[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, qq[8];
  for (int d = 0; d < 3; d++) {
    xb[d] = atom->x[ilo][d];
    xb[3 + d] = atom->x[ihi][d];
  }
  for (int d = 0; d < 4; d++) {
    qq[d] = atom->quat[ilo][d];
    qq[4 + d] = atom->quat[ihi][d];
  }
  blo[0] = 0;
  bhi[0] = 1;
  btype[0] = type;
  double entry[LDATA];
  store->read_ref(owner, m, entry[LR0], &entry[LQLO], &entry[LQHI], 1);
  const double *saved = slotbase;
  const int saved_stride = slotstride;
  slotbase = entry;
  slotstride = 1;
  kernel(1, 0, xb, zero, zero, qq, 0);

  const double L = out.l0[0] + out.dl[0];
  const double dtheta = block_dtheta(0, 0, type, qq);
  slotbase = saved;
  slotstride = saved_stride;
  double fh[3] = {out.fh[0][0], out.fh[1][0], out.fh[2][0]};
  double r[3] = {out.r[0][0], out.r[1][0], out.r[2][0]};
  fforce = dot3(fh, r) / (L * L);
  double fsh[3];
  for (int d = 0; d < 3; d++) fsh[d] = fh[d] - fforce * r[d];
  const double tension = (tensmode[type] == TENSION_POSITIVE && out.dl[0] < 0.0) ? 0.0 : out.dl[0];
  svector[0] = out.dl[0] / out.l0[0];
  svector[1] = dtheta;
  svector[2] = (tension + alpha[type] * dtheta) / (eps_crit[type] * out.l0[0]);
  svector[3] = std::sqrt(dot3(fsh, fsh));
  return out.en[0];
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
  bytes += static_cast<double>(maxlist) * sizeof(unsigned char);
  return bytes;
}
