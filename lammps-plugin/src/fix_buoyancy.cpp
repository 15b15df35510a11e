/* pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later (placeholder) */
#include "fix_buoyancy.h"
#include "error.h"
using namespace LAMMPS_NS;
FixBuoyancy::FixBuoyancy(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  error->all(FLERR, "fix buoyancy is not implemented yet");
}
int FixBuoyancy::setmask() { return 0; }
