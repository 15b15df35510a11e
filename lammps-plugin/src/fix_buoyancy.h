/* -*- c++ -*- ----------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later
   (placeholder: replaced by the fix buoyancy implementation)
------------------------------------------------------------------------- */
#ifndef LMP_FIX_BUOYANCY_H
#define LMP_FIX_BUOYANCY_H
#include "fix.h"
namespace LAMMPS_NS {
class FixBuoyancy : public Fix {
 public:
  FixBuoyancy(class LAMMPS *, int, char **);
  int setmask() override;
};
}    // namespace LAMMPS_NS
#endif
