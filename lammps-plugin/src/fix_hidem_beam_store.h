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

#include <cmath>
#include <cstdio>
#include <string>
#include <unordered_map>
#include <vector>

namespace LAMMPS_NS {

class FixHidemBeamStore : public Fix {
 public:
  // a bond slot as its users see it (get_slot/put_slot): rest length (0 = not
  // initialised yet), partner tag, then for the lower-tag and the higher-tag
  // end the bond frame (chord a, perpendicular b, c = a x b) in that
  // particle's body frame, as the unit quaternion (w x y z) whose rotation
  // matrix has the columns a, b, c
  static constexpr int NDATA = 10;
  static constexpr int R0 = 0, PARTNER = 1, QLO = 2, QHI = 6;
  // as it is kept (48 + 4 bytes instead of 80): NPACK doubles, the rest length
  // and each end's quaternion as its three components other than its largest
  // one, the quaternion's sign chosen to make that one positive (q and -q are
  // the same rotation); the dropped one is sqrt(1 - the others' squares), at
  // least 1/2, so it comes back to rounding (1e-16). Plus one key: bits 0-1
  // and 2-3 which component each end dropped, bits 4-31 the partner's tag
  // (its low 28 bits: exact up to 268,435,455 atoms, a check beyond)
  static constexpr int NPACK = 7, PLO = 1, PHI = 4;
  static constexpr unsigned int TAGBITS = 0x0FFFFFFFu;
  // restart and exchange values per slot: NPACK and the key
  static constexpr int NWIRE = NPACK + 1;
  // restart files of earlier plugin versions: the unpacked slot (NDATA values
  // a slot), or axes a and b of each end (14 values a slot): both still read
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
  void get_slot(int i, int m, double *s) const;
  void put_slot(int i, int m, const double *s);
  // slot m of local atom i holds a formed beam to the atom with this tag
  bool formed(int i, int m, tagint partner) const
  {
    return ref[i][m * NPACK] > 0.0 &&
        (key[i][m] >> 4) == (static_cast<unsigned int>(partner) & TAGBITS);
  }
  // rest length and both end frames of slot m of atom i, unpacked (one entry:
  // single() and the data files; component c of qlo at qlo[c * stride])
  void read_ref(int i, int m, double &r0, double *qlo, double *qhi, int stride) const
  {
    double drop[2];
    read_packed(i, m, r0, qlo, qhi, stride, drop[0], drop[1]);
    unpack_block(qlo, &drop[0], 1, stride);
    unpack_block(qhi, &drop[1], 1, stride);
  }
  // read_ref for a block: first the packed values of slot m of atom i (the
  // three kept components of each end at rows 0-2 of qlo/qhi, component c of
  // entry k at q[c * stride + k], and which one each dropped), then
  // unpack_block over the block's n entries (a loop the compiler vectorises)
  void read_packed(int i, int m, double &r0, double *qlo, double *qhi, int stride, double &droplo,
                   double &drophi) const
  {
    const double *p = &ref[i][m * NPACK];
    const unsigned int k = key[i][m];
    r0 = p[0];
    for (int c = 0; c < 3; c++) {
      qlo[c * stride] = p[PLO + c];
      qhi[c * stride] = p[PHI + c];
    }
    droplo = static_cast<double>(k & 3u);
    drophi = static_cast<double>((k >> 2) & 3u);
  }
  static void unpack_block(double *q, const double *drop, int n, int stride)
  {
    double *q0 = q, *q1 = q + stride, *q2 = q + 2 * stride, *q3 = q + 3 * stride;
#if defined(_OPENMP) || defined(HIDEM_OMP_SIMD)
#pragma omp simd
#endif
    for (int k = 0; k < n; k++) {
      const double c0 = q0[k], c1 = q1[k], c2 = q2[k], dr = drop[k];
      const double dd = 1.0 - c0 * c0 - c1 * c1 - c2 * c2;
      const double d = std::sqrt(dd > 0.0 ? dd : 0.0);
      q0[k] = (dr == 0.0) ? d : c0;
      q1[k] = (dr == 0.0) ? c0 : ((dr == 1.0) ? d : c1);
      q2[k] = (dr <= 1.0) ? c1 : ((dr == 2.0) ? d : c2);
      q3[k] = (dr == 3.0) ? d : c2;
    }
  }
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
  double **ref;                   // per-atom reference data, nslot * NPACK per atom
  unsigned int **key;             // per-atom slot keys (partner and dropped components)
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
  // censored by special_bonds lj 0): updated in the step after breaks (coul 1)
  // or just before the next neighbour-list build (coul 0; see schedule_rebuild)
  class HidemSpecial *special;
  bool special_due;    // breaks since the last update, not yet in the special lists
  size_t nseen;        // pending breaks of earlier steps (the rest are this step's)
  void schedule_rebuild();

  void sync_counts();
  void stop_overshoot(bigint nbreaks);
  void flush_log();
  void resize_slots(int);
  void clear_row(int i);
  void put_wire(int i, int m, const double *w);
};

}    // namespace LAMMPS_NS

#endif
