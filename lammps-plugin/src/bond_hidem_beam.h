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

 protected:
  // per-type input
  double *youngs, *poisson, *width, *eps_crit, *alpha;
  double *gamma_n, *gamma_s, *gamma_r, *gamma_t;
  int *breakable, *rotmode, *torsion;
  // per-type derived stiffness factors (multiplied by 1/L0, 1/L0^3 ... per bond)
  double *ea, *ei, *gj;

  FixHidemBeamStore *store;
  int *slotmap;    // bondlist index -> slot in the owner's bond list (cache)
  int maxslotmap;

  std::string logfile;    // break log, "" = none; settings keyword "log"
  int logevery;
  double r0max;

  void allocate();
  void make_store();
  int find_slot(int i1, int i2, int type);
  void init_reference(double *s, int ilo, int ihi);
  struct Eval;
  void evaluate(int type, const double *s, int ilo, int ihi, Eval &ev, int want_forces);
};

}    // namespace LAMMPS_NS

#endif
