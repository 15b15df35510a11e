/* ----------------------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   Broken beams leave the 1-2 special lists. See hidem_special.h.
------------------------------------------------------------------------- */

#include "hidem_special.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"

#include <cmath>

using namespace LAMMPS_NS;

/* ----------------------------------------------------------------------
   the mode, the special lists checked, and every broken beam (type 0)
   taken out of them; collective
------------------------------------------------------------------------- */

void HidemSpecial::setup()
{
  pending.clear();
  upkeep = NONE;
  // no contacts, or beam partners that touch as any pair does: nothing to do
  if (!force->pair || force->special_lj[1] == 1.0) return;

  // a broken beam's particles are then no special pair at all, which is what
  // they would be as 1-3 or 1-4 neighbours only with those weights at 1
  if (force->special_lj[2] != 1.0 || force->special_lj[3] != 1.0)
    error->all(FLERR,
               "Bond hidem/beam: special_bonds lj {} {} {} censors the contacts of intact beams "
               "and of their neighbours' neighbours; a broken beam's particles are taken out of "
               "each other's 1-2 list, which needs 1-3 and 1-4 weights of 1: use special_bonds "
               "lj 0 1 1 coul 1 1 1 (bonded pairs kept in the neighbour list, skipped) or "
               "lj 0 1 1 coul 0 1 1 (left out of it), or lj 1 1 1 (contacts between all "
               "particles)",
               force->special_lj[1], force->special_lj[2], force->special_lj[3]);
  const int nlocal = atom->nlocal;

  // pairs in the list with their 1-2 flag: clear it; pairs left out of it
  // (both 1-2 weights 0) or lists this cannot edit: rebuild them
  upkeep = (neighbor->special_flag[1] == 2) ? FLAGS : REBUILD;
  for (int l = 0; l < neighbor->nlist; l++) {
    NeighList *list = neighbor->lists[l];
    if (list->copy) continue;
    if (list->listskip || list->ghost || list->kokkos) upkeep = REBUILD;
  }

  // the broken beams LAMMPS's special build counted as bonds (restart and
  // data files bring them back as type-0 bonds)
  tagint *tag = atom->tag;
  int *num_bond = atom->num_bond;
  int **bond_type = atom->bond_type;
  tagint **bond_atom = atom->bond_atom;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < num_bond[i]; m++) {
      if (bond_type[i][m] != 0) continue;
      const tagint p = bond_atom[i][m];
      drop(i, p);
      const int j = atom->map(p);
      if (j >= 0 && j < nlocal)
        drop(j, tag[i]);
      else if (force->newton_bond)    // the partner's rank does not know of this bond
        note_break(tag[i], p);
    }
  update(false);
}

/* ---------------------------------------------------------------------- */

void HidemSpecial::update(bool flags)
{
  if (upkeep == NONE) return;
  std::vector<tagint> all;
  gather(all);
  pending.clear();
  const int nlocal = atom->nlocal;
  for (size_t k = 0; k + 1 < all.size(); k += 2)
    for (int end = 0; end < 2; end++) {
      const tagint self = all[k + end], partner = all[k + 1 - end];
      const int i = atom->map(self);
      if (i < 0 || i >= nlocal) continue;
      if (drop(i, partner) && flags) unflag(i, partner);
    }
}

/* ----------------------------------------------------------------------
   how close this rank's broken pairs (not in the contact lists yet) are to
   their pair cutoff and to touching (see hidem_special.h)
------------------------------------------------------------------------- */

void HidemSpecial::gaps(size_t from, size_t to, double &reach, double &touch) const
{
  reach = touch = HUGE_VAL;
  double **x = atom->x;
  double *radius = atom->radius;
  int *type = atom->type;
  double **cutsq = force->pair->cutsq;
  for (size_t k = from; k < to; k++) {
    const int i = atom->map(pending[2 * k]);
    int j = atom->map(pending[2 * k + 1]);
    if (i < 0 || j < 0) {    // cannot tell how close: rebuild
      reach = -HUGE_VAL;
      continue;
    }
    j = domain->closest_image(i, j);
    const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double cut = cutsq ? std::sqrt(cutsq[type[i]][type[j]]) : force->pair->cutforce;
    const double contact = radius ? std::fmin(cut, radius[i] + radius[j]) : cut;
    reach = std::fmin(reach, r - cut);
    touch = std::fmin(touch, r - contact);
  }
}

/* ----------------------------------------------------------------------
   every rank's pending pairs, on every rank
------------------------------------------------------------------------- */

void HidemSpecial::gather(std::vector<tagint> &all) const
{
  const int nprocs = comm->nprocs;
  if (nprocs == 1) {
    all = pending;
    return;
  }
  int n = static_cast<int>(pending.size());
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  int total = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = total;
    total += counts[p];
  }
  all.resize(total);
  MPI_Allgatherv(pending.data(), n, MPI_LMP_TAGINT, all.data(), counts.data(), displs.data(),
                 MPI_LMP_TAGINT, world);
}

/* ----------------------------------------------------------------------
   take `partner` out of the 1-2 part of local atom i's special list (the
   1-3 and 1-4 parts move up one place); true if it was there
------------------------------------------------------------------------- */

bool HidemSpecial::drop(int i, tagint partner)
{
  int *ns = atom->nspecial[i];
  tagint *list = atom->special[i];
  int m = 0;
  while (m < ns[0] && list[m] != partner) m++;
  if (m == ns[0]) return false;
  for (; m < ns[2] - 1; m++) list[m] = list[m + 1];
  ns[0]--;
  ns[1]--;
  ns[2]--;
  nremoved++;
  return true;
}

/* ----------------------------------------------------------------------
   the pair (i, partner) in the built neighbour lists is no longer a 1-2 pair
------------------------------------------------------------------------- */

void HidemSpecial::unflag(int i, tagint partner)
{
  tagint *tag = atom->tag;
  for (int l = 0; l < neighbor->nlist; l++) {
    NeighList *list = neighbor->lists[l];
    if (list->copy || !list->firstneigh || i >= list->maxatom) continue;
    int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (tag[j] == partner) jlist[jj] = j;
    }
  }
}
