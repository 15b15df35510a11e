/* -*- c++ -*- ----------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   bond_style hidem/beam: breakable Euler-Bernoulli beam between two finite
   size particles (HiDEM), in an objective co-rotational form. The elastic
   energy is a function of the bond's current length, of the deviation of each
   end's material bond axis from the chord, and of the relative twist; forces
   and torques are its exact gradient, so energy is conserved and a rigid
   rotation of any size gives no load. Small deformations reproduce the
   12x12 Euler-Bernoulli beam stiffness matrix. See doc/bond_hidem_beam.rst.
------------------------------------------------------------------------- */

#ifndef LMP_BOND_HIDEM_BEAM_H
#define LMP_BOND_HIDEM_BEAM_H

#include "bond.h"

#if defined(__GNUC__) || defined(__clang__)
#define HIDEM_RESTRICT __restrict__
#else
#define HIDEM_RESTRICT
#endif

#include <string>

namespace LAMMPS_NS {

class FixHidemBeamStore;

class BondHidemBeam : public Bond {
 public:
  BondHidemBeam(class LAMMPS *);
  ~BondHidemBeam() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double equilibrium_distance(int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  double single(int, double, int, int, double &) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;

  enum { ROT_ANGLE = 0, ROT_MAXCOMP = 1 };
  enum { TORSION_HIDEM = 0, TORSION_SAINT_VENANT = 1 };
  enum { TENSION_SIGNED = 0, TENSION_POSITIVE = 1 };

 protected:
  // per-type input
  double *youngs, *poisson, *width, *eps_crit, *alpha;
  double *gamma_n, *gamma_s, *gamma_r, *gamma_t;
  int *breakable, *rotmode, *torsion, *tensmode;
  // per-type derived stiffness factors (multiplied by 1/L0, 1/L0^3 ... per bond)
  double *ea, *ei, *gj;

  FixHidemBeamStore *store;
  // for every bondlist entry, its bond slot in the owner's (i1's) slots of
  // the store (NOSLOT: broken), checked against the atom's bond list at each
  // use; the kernel reads the references of a block gathered from the
  // slots into bref (component c of block bond k at bref[c][k])
  static constexpr int LR0 = 0, LQLO = 1, LQHI = 5, LDATA = 9;
  static constexpr unsigned char NOSLOT = 255;
  unsigned char *listslot;
  int maxlist;
  int last_nbondlist;
  int **last_bondlist;

  // bonds are evaluated in blocks: gathered, computed by a vectorisable
  // kernel into per-bond arrays, then scattered
  static constexpr int BLOCK = 128;
  int blo[BLOCK], bhi[BLOCK], btype[BLOCK];
  double bref[LDATA][BLOCK];
  double bdrop[2][BLOCK];    // the packed store's dropped component of each end's frame
  const double
      *slotbase;    // reference component c of list entry n at slotbase[c * slotstride + n]
  int slotstride;
  struct Block {
    double fh[3][BLOCK], tl[3][BLOCK], th[3][BLOCK], r[3][BLOCK];
    double en[BLOCK], dl[BLOCK], l0[BLOCK], sn[BLOCK], cs[BLOCK], ths[BLOCK];
    double s1[BLOCK], s2[BLOCK], s3[BLOCK], chk[BLOCK];
    int brk[BLOCK];    // the fracture criterion may be crossed: the scatter decides exactly
    int att[BLOCK];    // brk, or the bond fails a check: the scatter's slow path
  } out;

  std::string logfile;    // break log, "" = none; settings keyword "log"
  int logevery;
  double overshoot;    // settings keyword "overshoot": largest allowed criterion rise per step
                       // over eps_c L0 of a breaking beam; 0 = off
  double r0max;

  void allocate();
  void make_store();
  int find_slot(int i1, int i2, int type);
  void fill_list_entry(int n);
  void init_reference(double *s, int ilo, int ihi);
  void kernel(int nb, int base, const double *HIDEM_RESTRICT xb, const double *HIDEM_RESTRICT vb,
              const double *HIDEM_RESTRICT wb, const double *HIDEM_RESTRICT qb, int damping);
  template <int DAMPING, int UNIFORM>
  void kernel_t(int nb, int base, const double *HIDEM_RESTRICT xb, const double *HIDEM_RESTRICT vb,
                const double *HIDEM_RESTRICT wb, const double *HIDEM_RESTRICT qb);
  int attend(int k, int n, int type, int can_break, const double *qbase);
  double block_dtheta(int k, int base, int type, const double *qb);
  double step_rise(int k, int type) const;
  double verlet_bound(int type, double L0, int i, int j) const;
};

}    // namespace LAMMPS_NS

#endif
