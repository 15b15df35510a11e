/* -*- c++ -*- ----------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   Internal fix created by bond_style hidem/beam (ID "hidem_beam").
   It owns the per-bond reference state (rest length and the reference
   orientation of the bond in the body frame of each end particle), which
   travels with the atom that stores the bond, and it counts and logs the
   breaks. Users read it as f_hidem_beam[1..7] (see doc/bond_hidem_beam.rst).
   It also writes the beams' reference state and the broken beams to data
   files (section HidemBeams, header lines "N hidem/beam beams" and "A T R
   hidem/beam breaks") and reads them back with
   read_data FILE add merge fix hidem_beam hidem/beam HidemBeams.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_HIDEM_BEAM_STORE_H
#define LMP_FIX_HIDEM_BEAM_STORE_H

#include "fix.h"

#include <cstdio>
#include <string>
#include <unordered_map>
#include <vector>

namespace LAMMPS_NS {

class FixHidemBeamStore : public Fix {
 public:
  // layout of one bond slot: rest length (0 = not initialised yet), partner
  // tag, then for the lower-tag and the higher-tag end the bond frame (chord
  // a, perpendicular b, c = a x b) in that particle's body frame, as the unit
  // quaternion (w x y z) whose rotation matrix has the columns a, b, c
  static constexpr int NDATA = 10;
  static constexpr int R0 = 0, PARTNER = 1, QLO = 2, QHI = 6;
  // restart files of earlier plugin versions hold axes a and b of each end
  // instead (14 values per slot): still read
  static constexpr int NDATA_AXES = 14, ALO_AXES = 2, AHI_AXES = 8;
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
  void setup_pre_exchange() override;
  void pre_exchange() override;
  void pre_force(int) override;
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

  // data files: one line per beam, "atom1 atom2 type L0 q1 q2", atom1 the
  // atom that stores the bond, q1/q2 the beam's reference frame at each end
  // in the space frame (w x y z); broken beams have type 0
  static constexpr int NDATACOL = 12;
  void write_data_header(FILE *, int) override;
  void write_data_section_size(int, int &, int &) override;
  void write_data_section_pack(int, double **) override;
  void write_data_section_keyword(int, FILE *) override;
  void write_data_section(int, FILE *, int, double **, int) override;
  void read_data_header(char *) override;
  void read_data_section(char *, int, char *, tagint) override;
  bigint read_data_skip_lines(char *) override;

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
  // a beam broke (counted on this rank): its particles may touch from the next step
  void note_break(tagint a, tagint b);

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

  // data files. A record read (pass 1 of read_data, before the Bonds) waits
  // in `pending`, under the tag of the atom it belongs to, until read_data
  // gives that atom its bonds and calls set_arrays (data_fix_compute_variable)
  static constexpr int NPEND = 11;    // partner, type, L0, own frame q, partner's frame q
  bigint ndata_write;                 // records a write_data writes (counted at init)
  bigint ndata_header;                // records the data file's header announces, -1 = none
  bigint ndata_read;                  // lines read from the section so far (every rank)
  bigint ndata_kept;                  // of those, kept on this rank for their atom1
  bigint data_breaks[3];              // the header's break counts
  std::unordered_map<tagint, std::vector<double>> pending;
  bigint count_data_records() const;
  int data_record(int i, int m, double *row) const;
  void parse_data_line(char *line, tagint id_offset);
  void apply_pending(int i);
  void check_data_read();

  // the 1-2 special lists without the broken beams (contacts of intact beams
  // censored by special_bonds lj 0): updated in the step after breaks
  class HidemSpecial *special;
  bool special_due;    // breaks in the last step, not yet in the special lists

  void sync_counts();
  void stop_overshoot(bigint nbreaks);
  void flush_log();
  void resize_slots(int);
};

}    // namespace LAMMPS_NS

#endif
