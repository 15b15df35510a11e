/* -*- c++ -*- ----------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   Internal fix created by bond_style hidem/beam (ID "hidem_beam").
   It owns the per-bond reference state (rest length and the reference
   orientation of the bond in the body frame of each end particle), which
   travels with the atom that stores the bond, and it counts and logs the
   breaks. Users read it as f_hidem_beam[1..6] (see doc/bond_hidem_beam.rst).
------------------------------------------------------------------------- */

#ifndef LMP_FIX_HIDEM_BEAM_STORE_H
#define LMP_FIX_HIDEM_BEAM_STORE_H

#include "fix.h"

#include <cstdio>
#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixHidemBeamStore : public Fix {
 public:
  // layout of one bond slot: rest length (0 = not initialised yet), partner
  // tag, then for the lower-tag and the higher-tag end the bond frame's
  // first two axes (chord a, perpendicular b) in that particle's body frame
  static constexpr int NDATA = 14;
  static constexpr int R0 = 0, PARTNER = 1, ALO = 2, AHI = 8;
  // one break record: step, tag_lo, tag_hi, x, y, z, strain, dtheta,
  // tension term / (eps_c L0), rotation term / (eps_c L0), bond type
  static constexpr int NRECORD = 11;
  // the break with the largest criterion rise of a step: tag_lo, tag_hi,
  // type, criterion / (eps_c L0) at the break, Verlet bound of the beam, rise
  static constexpr int NRISE = 6;

  FixHidemBeamStore(class LAMMPS *, int, char **);
  ~FixHidemBeamStore() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  void post_run() override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  double compute_scalar() override;
  double compute_vector(int) override;
  double memory_usage() override;

  // used by BondHidemBeam
  double *slot(int i, int m) { return &ref[i][m * NDATA]; }
  const double *base() const { return ref ? ref[0] : nullptr; }    // rows are contiguous
  int nslot_per_atom() const { return nslot; }
  void record_break(const double *rec, int tension_dominated);
  void open_log(const std::string &file, int every);
  void note_rise(double rise, const double *info);
  void set_overshoot(double limit) { overshoot = limit; }
  void note_close_bond(double ratio);

 private:
  int nslot;                      // bond slots per atom (atom->bond_per_atom)
  int nmax_alloc;                 // rows allocated in ref
  double **ref;                   // per-atom reference data, nslot * NDATA per atom
  bigint nbreak[3];               // global: all, tension-dominated, rotation-dominated
  bigint nlocal_new[3];           // local breaks not yet summed into nbreak
  bigint nstep_breaks;            // global breaks in the last completed step
  std::vector<double> records;    // local break records not yet written
  FILE *logfp;
  std::string logfile;
  int logevery;
  bigint last_flush;
  // the time-step check (bond_style hidem/beam overshoot): the rise of the
  // criterion over eps_c L0 in the step a beam broke, averaged over the
  // breaks of a step (at least 4 counted), may not exceed overshoot (0 = off)
  double overshoot;
  double rise_sum;            // sum of the rises of this rank's breaks since the last sync
  double rise_info[NRISE];    // this rank's break with the largest rise since then
  double rise_step;           // global mean rise of the breaks of the last completed step
  double rise_max;            // largest rise_step of this run
  // beams formed between particles closer than half their mean diameter
  // (overlapping particles in a data file): counted here, warned at setup
  bigint nclose;
  double close_min;    // smallest rest length / mean diameter among them

  void warn_close_bonds();

  void sync_counts();
  void stop_overshoot(bigint nbreaks);
  void flush_log();
  void resize_slots(int);
};

}    // namespace LAMMPS_NS

#endif
