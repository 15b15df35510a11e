/* -*- c++ -*- ----------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   Contacts between the particles of a beam: the 1-2 special list holds a
   particle's beam partners, so with special_bonds lj 0 (1-2 weight 0) the
   pair style leaves a beam's two particles out while the beam holds. When a
   beam breaks, this class takes each end out of the other's special list
   (collectively: the other end may live on another MPI rank) and brings the
   pair into the contact neighbour list by the step its particles may touch:
     - weights lj 0 coul 1 (pairs in the list, flagged as 1-2): the flag of
       the pair's entry is cleared in the lists (no rebuild);
     - weights lj 0 coul 0 (pairs not in the list): the special lists are
       updated before the next neighbour-list build, and a build is forced
       in the next step only if a broken pair may come within its pair
       cutoff by then (gaps, against the largest step of any particle, in
       FixHidemBeamStore::schedule_rebuild);
       until the build no broken pair can touch, so the contacts are the
       same as if the pair had been in the list all along.
   Broken beams that a restart or data file brings back (type 0, which
   LAMMPS's special build counts as bonds) are taken out at each run's setup.
   Nothing is done without a pair style or with a 1-2 lj weight of 1; the
   1-3 and 1-4 lj weights must be 1 (a broken pair becomes no special pair
   at all, which is what a 1-3 or 1-4 pair is then). Used by
   FixHidemBeamStore (not a style of its own).
------------------------------------------------------------------------- */

#ifndef LMP_HIDEM_SPECIAL_H
#define LMP_HIDEM_SPECIAL_H

#include "pointers.h"

#include <vector>

namespace LAMMPS_NS {

class HidemSpecial : protected Pointers {
 public:
  enum Mode { NONE, FLAGS, REBUILD };

  HidemSpecial(class LAMMPS *lmp) : Pointers(lmp) {}

  // at each run's setup, before the neighbour lists are built: choose the
  // mode and take the broken beams out of the special lists (collective)
  void setup();
  Mode mode() const { return upkeep; }
  // a beam between atoms with these tags broke on this rank (counted once)
  void note_break(tagint a, tagint b)
  {
    if (upkeep == NONE) return;
    pending.push_back(a);
    pending.push_back(b);
  }
  // the breaks noted on all ranks since the last update (collective; the
  // caller knows from its step sums that there were some): special lists,
  // and with `flags` the entries of the built neighbour lists
  void update(bool flags);
  // REBUILD mode, this rank's broken pairs not in the contact lists yet,
  // pending[2 from .. 2 to): the smallest centre distance less the pair
  // cutoff of their types (reach), and less the distance at which they
  // touch, the smaller of that cutoff and their two radii (touch);
  // +HUGE_VAL if there is none; reach -HUGE_VAL if a pair's atom is not here
  void gaps(size_t from, size_t to, double &reach, double &touch) const;
  size_t npending() const { return pending.size() / 2; }
  // pairs taken out of special lists by this rank in this run (diagnostics)
  bigint removed() const { return nremoved; }

 private:
  Mode upkeep = NONE;
  std::vector<tagint> pending;    // (a, b) tag pairs of beams broken since the last update
  bigint nremoved = 0;

  void gather(std::vector<tagint> &all) const;
  bool drop(int i, tagint partner);
  void unflag(int i, tagint partner);
};

}    // namespace LAMMPS_NS

#endif
